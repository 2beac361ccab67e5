#include "harness.hpp"

#include <algorithm>
#include <numeric>

namespace clps::bench {

std::vector<Command>& commands() {
  static std::vector<Command> list;
  return list;
}

Timing timeIt(const std::function<void()>& fn, int minReps, double minSeconds, int maxReps) {
  using clock = std::chrono::steady_clock;
  fn();  // warm-up: first launches pay PoCL's code generation for new local sizes
  std::vector<double> samples;
  const auto start = clock::now();
  while (static_cast<int>(samples.size()) < maxReps &&
         (static_cast<int>(samples.size()) < minReps ||
          std::chrono::duration<double>(clock::now() - start).count() < minSeconds)) {
    const auto t0 = clock::now();
    fn();
    samples.push_back(std::chrono::duration<double>(clock::now() - t0).count());
  }
  Timing t;
  t.reps = static_cast<int>(samples.size());
  std::sort(samples.begin(), samples.end());
  t.min = samples.front();
  t.median = samples[samples.size() / 2];
  t.mean = std::accumulate(samples.begin(), samples.end(), 0.0) / samples.size();
  return t;
}

nlohmann::json Peak::toJson() const {
  return {{"device_fma_gflops", deviceFmaGflops},
          {"host_fma_gflops", hostFmaGflops},
          {"device_over_host_fma", hostFmaGflops > 0 ? deviceFmaGflops / hostFmaGflops : 0.0},
          {"device_triad_gbs", deviceTriadGBs},
          {"device_copy_gbs", deviceCopyGBs},
          {"host_threads", hostThreads}};
}

nlohmann::json KernelRecord::toJson(const Peak& peak) const {
  const double s = timing.median;
  const double gflops = s > 0 ? flop / s * 1e-9 : 0;
  return {{"name", name},
          {"shape", shape},
          {"time_ms_median", s * 1e3},
          {"time_ms_min", timing.min * 1e3},
          {"reps", timing.reps},
          {"gflop", flop * 1e-9},
          {"gflops", gflops},
          {"gbs", s > 0 ? bytes / s * 1e-9 : 0},
          {"fraction_of_fma_peak", peak.deviceFmaGflops > 0 ? gflops / peak.deviceFmaGflops : 0.0}};
}

nlohmann::json deviceJson(const cl::DeviceInfo& d) {
  return {{"index", d.index},           {"platform", d.platformName}, {"name", d.name},
          {"type", d.typeName()},       {"class", cl::deviceClassName(d.deviceClass)},
          {"driver", d.driverVersion},  {"compute_units", d.computeUnits}};
}

}  // namespace clps::bench
