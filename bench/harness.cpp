#include "harness.hpp"

#include <algorithm>
#include <cmath>
#include <ctime>
#include <numeric>
#include <iostream>
#include <map>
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

OpBench::OpBench(cl::Context& ctx, const Peak& peak, double seconds, bool cpuTime, int minReps)
    : ctx_(ctx), peak_(peak), seconds_(seconds), minReps_(minReps) {
  // The CPU-time fraction divides by the same probe measurePeak timed.
  if (cpuTime) peakPerCpuSecond_ = fmaPeakPerCpuSecond(ctx, 0.6);
}

void OpBench::run(const nn::OpCase& c, const std::string& prefix, const nlohmann::json& extraShape) {
  const std::vector<nn::PassRunner> runners = c.build(ctx_);
  const nn::OpCheck check = nn::checkOpCase(ctx_, c, runners, c.callBatch ? 1 : c.n, 97);
  if (!check.passed()) throw clps::Error("reference check failed:\n" + check.failures());
  const nlohmann::json checks = check.toJson();
  // Small non-zero inputs (no denormals, no NaN), each tensor once; a pass's outputs while it is timed.
  std::map<std::string, cl::Buffer> inputs;
  for (const auto& t : c.inputs) {
    std::vector<float> host(t.count);
    for (size_t i = 0; i < host.size(); ++i) host[i] = t.scale * static_cast<float>(1 + (i * 7919) % 13) / 13.0f;
    if (t.shape) t.shape(host);
    inputs.emplace(t.name, cl::Buffer(ctx_, std::max<size_t>(host.size(), 1) * sizeof(float)));
    inputs.at(t.name).write(host);
  }
  nlohmann::json shape = c.shape;
  shape.update(extraShape);
  for (size_t k = 0; k < c.passes.size(); ++k) {
    const nn::OpPass& p = c.passes[k];
    std::vector<const cl::Buffer*> in;
    for (const auto& name : p.reads) in.push_back(&inputs.at(name));
    std::vector<cl::Buffer> outs;
    for (size_t i = 0; i < p.writes.size(); ++i) {
      outs.emplace_back(ctx_, std::max<size_t>(p.writes[i].count, 1) * sizeof(float));
      const std::string from = i < p.startsFrom.size() ? p.startsFrom[i] : "";
      if (!from.empty()) outs.back().copyFrom(inputs.at(from), p.writes[i].count * sizeof(float));
    }
    std::vector<cl::Buffer*> out;
    for (auto& b : outs) out.push_back(&b);
    const auto call = [&] {
      runners[k].run(in, out, c.n);
      ctx_.finish();
    };
    KernelRecord r{prefix + p.name, shape, p.flop, p.bytes, timeIt(call, minReps_, seconds_)};
    nlohmann::json j = r.toJson(peak_);
    j["options"] = runners[k].options;
    j["reference_check"] = checks.at(p.name);
    j["fraction_of_triad_bandwidth"] = peak_.deviceTriadGBs > 0 ? j["gbs"].get<double>() / peak_.deviceTriadGBs : 0.0;
    if (peakPerCpuSecond_ > 0 && p.flop > 0)
      j["cpu_time_fraction_of_fma_peak"] = flopPerCpuSecond(call, p.flop, 3, seconds_ / 3) / peakPerCpuSecond_;
    std::cerr << r.name << " " << c.describe << ": " << j["time_ms_median"].get<double>() << " ms, "
              << j["gflops"].get<double>() << " GFLOP/s, " << j["gbs"].get<double>() << " GB/s";
    if (j.contains("cpu_time_fraction_of_fma_peak"))
      std::cerr << ", by CPU time " << j["cpu_time_fraction_of_fma_peak"].get<double>() << " of peak";
    std::cerr << "\n";
    records_.push_back(std::move(j));
  }
}

nlohmann::json kernelBenchJson(const std::string& benchmark, const cl::DeviceInfo& device, const OpBench& bench,
                               const Peak& peak, const nlohmann::json& extra) {
  nlohmann::json j = {{"benchmark", benchmark}, {"device", deviceJson(device)}, {"peak", peak.toJson()}};
  if (bench.peakPerCpuSecond() > 0) j["peak"]["device_fma_gflop_per_cpu_second"] = bench.peakPerCpuSecond() * 1e-9;
  j.update(extra);
  j["records"] = bench.records();
  return j;
}

std::string benchConvOverrides(const std::string& conv) {
  std::string overrides;
  size_t start = 0;
  for (bool first = true;; first = false) {
    const size_t comma = conv.find(',', start);
    const std::string part = conv.substr(start, comma == std::string::npos ? std::string::npos : comma - start);
    overrides += (first ? cl::convAlgorithmOverrides(part) : part) + " ";
    if (comma == std::string::npos) break;
    start = comma + 1;
  }
  return overrides;
}

CLI::Validator benchConvValidator() {
  return CLI::Validator(
      [](std::string& v) -> std::string {
        try {
          (void)benchConvOverrides(v);
          return {};
        } catch (const std::exception& e) {
          return e.what();
        }
      },
      "direct|winograd|auto[,family.name=value...]");
}

}  // namespace clps::bench
