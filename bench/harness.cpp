#include "harness.hpp"

#include <algorithm>
#include <cmath>
#include <ctime>
#include <numeric>
#include <sstream>

#include "clps/runtime/error.hpp"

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

FmaProbe::FmaProbe(cl::Context& ctx) : ctx_(ctx) {
  // The probe's vector (kernels/peak.cl): a CPU's native float width, 8 or 16 lanes; 16 elsewhere.
  const int lanes = ctx.device().deviceClass == cl::DeviceClass::Cpu ? ctx.device().nativeFloatLanes() : 16;
  kernel_ = ctx.kernel("peak", "fma_peak", "-DPEAK_VEC=" + std::to_string(lanes));
  // Enough work-items to fill every compute unit many times over; each does 12 chains of
  // `lanes`-lane FMAs per iteration.
  global_ = cl::roundUp(std::max<size_t>(ctx.device().computeUnits, 1) * 256, local_);
  const int iters = ctx.device().deviceClass == cl::DeviceClass::Cpu ? 20000 : 200000;
  out_ = cl::Buffer(ctx, global_ * sizeof(float));
  kernel_.setArgs(out_, iters, 0.999f, 0.001f);
  flop_ = 2.0 * lanes * 12 * static_cast<double>(iters) * static_cast<double>(global_);
}

void FmaProbe::run() { cl::launch(ctx_, kernel_, global_, local_).wait(); }

double processCpuSeconds() {
  timespec t{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}

double flopPerCpuSecond(const std::function<void()>& fn, double flop, int rounds, double minSeconds) {
  fn();  // warm-up
  double best = 0;
  for (int r = 0; r < rounds; ++r) {
    int calls = 0;
    const double c0 = processCpuSeconds();
    const auto t0 = std::chrono::steady_clock::now();
    do {
      fn();
      ++calls;
    } while (std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() < minSeconds);
    best = std::max(best, flop * calls / (processCpuSeconds() - c0));
  }
  return best;
}

double fmaPeakPerCpuSecond(cl::Context& ctx, double seconds) {
  FmaProbe probe(ctx);
  return flopPerCpuSecond([&] { probe.run(); }, probe.flop(), 3, seconds / 3);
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

nlohmann::json checkAgainstReference(const std::string& what, const std::vector<float>& got,
                                     const std::vector<double>& ref, nn::Tolerance tol) {
  if (got.size() != ref.size())
    throw clps::Error(what + ": reference check: " + std::to_string(got.size()) + " outputs against " +
                      std::to_string(ref.size()) + " reference values");
  size_t bad = 0;
  double maxAbs = 0;
  std::ostringstream first;
  for (size_t i = 0; i < ref.size(); ++i) {
    const double d = std::abs(static_cast<double>(got[i]) - ref[i]);
    if (!(d <= tol.atol + tol.rtol * std::abs(ref[i]))) {  // also catches NaN
      if (bad < 5) first << "; [" << i << "] " << got[i] << " against " << ref[i];
      ++bad;
    }
    if (!(d <= maxAbs)) maxAbs = d;
  }
  if (bad > 0) {
    std::ostringstream msg;
    msg << what << ": reference check failed: " << bad << " of " << ref.size()
        << " elements outside |d| <= " << tol.atol << " + " << tol.rtol << " |ref|" << first.str();
    throw clps::Error(msg.str());
  }
  return {
      {"passed", true}, {"elements", ref.size()}, {"max_abs_error", maxAbs}, {"atol", tol.atol}, {"rtol", tol.rtol}};
}

std::vector<float> randomFloats(size_t count, std::mt19937& rng, float scale) {
  std::uniform_real_distribution<float> u(-scale, scale);
  std::vector<float> v(count);
  for (auto& x : v) x = u(rng);
  return v;
}

}  // namespace clps::bench
