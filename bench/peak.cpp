// clps-bench peak: the FMA throughput of an OpenCL kernel and of a native vectorised C++ loop on
// the host, and the device's copy/triad bandwidth, measured in one run.
#include <iostream>
#include <thread>

#include "clps/cli/app.hpp"
#include "harness.hpp"

namespace clps::bench {
namespace {

// Native host peak: 12 independent chains of 16-float vectors (GCC vector extension, compiled
// with -march=native: one AVX-512 register each on this machine), one chain per FMA in flight.
using v16 = float __attribute__((vector_size(64)));
constexpr int kChains = 12;  // independent FMA chains per thread

float hostFmaLoop(long iters, float seed) {
  // Named variables, not an array: GCC then keeps every chain in a register.
  const v16 m = v16{} + 0.999f, c = v16{} + 0.001f;
  v16 a0 = v16{} + seed, a1 = a0 + 0.01f, a2 = a0 + 0.02f, a3 = a0 + 0.03f, a4 = a0 + 0.04f, a5 = a0 + 0.05f;
  v16 a6 = a0 + 0.06f, a7 = a0 + 0.07f, a8 = a0 + 0.08f, a9 = a0 + 0.09f, a10 = a0 + 0.10f, a11 = a0 + 0.11f;
  for (long i = 0; i < iters; ++i) {  // a * m + c contracts to one FMA under -march=native
    a0 = a0 * m + c, a1 = a1 * m + c, a2 = a2 * m + c, a3 = a3 * m + c, a4 = a4 * m + c, a5 = a5 * m + c;
    a6 = a6 * m + c, a7 = a7 * m + c, a8 = a8 * m + c, a9 = a9 * m + c, a10 = a10 * m + c, a11 = a11 * m + c;
  }
  const v16 s = ((a0 + a1) + (a2 + a3)) + ((a4 + a5) + (a6 + a7)) + ((a8 + a9) + (a10 + a11));
  float sum = 0;
  for (int l = 0; l < 16; ++l) sum += s[l];
  return sum;
}

double measureHostFma(int threads, double seconds) {
  const long iters = 2'000'000;
  const double flopPerThread = 2.0 * 16 * kChains * iters;
  double best = 0;
  const auto start = std::chrono::steady_clock::now();
  do {
    std::vector<std::thread> pool;
    std::vector<float> sink(threads);
    const auto t0 = std::chrono::steady_clock::now();
    for (int t = 0; t < threads; ++t) pool.emplace_back([&, t] { sink[t] = hostFmaLoop(iters, 0.1f * t); });
    for (auto& th : pool) th.join();
    const double dt = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    best = std::max(best, flopPerThread * threads / dt * 1e-9);
    if (sink[0] == 12345.0f) std::cerr << "";  // keeps the result observable
  } while (std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count() < seconds);
  return best;
}

double measureDeviceFma(cl::Context& ctx, double seconds) {
  FmaProbe probe(ctx);
  const Timing t = timeIt([&] { probe.run(); }, 3, seconds);
  return probe.flop() / t.min * 1e-9;
}

std::pair<double, double> measureDeviceBandwidth(cl::Context& ctx, double seconds) {
  const int n16 = 4 << 20;  // 64 Mi floats, 256 MiB per array: far beyond any cache
  const size_t bytes = static_cast<size_t>(n16) * 16 * sizeof(float);
  cl::Buffer a(ctx, bytes), b(ctx, bytes), dst(ctx, bytes);
  a.fillZero();
  b.fillZero();
  cl::Kernel triad = ctx.kernel("peak", "triad");
  cl::Kernel copy = ctx.kernel("peak", "copy");
  triad.setArgs(dst, a, b, 0.5f, n16);
  copy.setArgs(dst, a, n16);
  const size_t local = 64;
  const Timing tt = timeIt([&] { cl::launch(ctx, triad, n16, local).wait(); }, 3, seconds);
  const Timing tc = timeIt([&] { cl::launch(ctx, copy, n16, local).wait(); }, 3, seconds);
  return {3.0 * bytes / tt.min * 1e-9, 2.0 * bytes / tc.min * 1e-9};
}

}  // namespace

Peak measurePeak(cl::Context& ctx, double secondsPerProbe) {
  Peak p;
  p.hostThreads = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  // Interleave device and host probes and keep the best of each: on a shared machine a
  // neighbour's burst then hurts both sides alike rather than only one.
  for (int round = 0; round < 2; ++round) {
    p.deviceFmaGflops = std::max(p.deviceFmaGflops, measureDeviceFma(ctx, secondsPerProbe / 2));
    p.hostFmaGflops = std::max(p.hostFmaGflops, measureHostFma(p.hostThreads, secondsPerProbe / 2));
  }
  std::tie(p.deviceTriadGBs, p.deviceCopyGBs) = measureDeviceBandwidth(ctx, secondsPerProbe);
  return p;
}

namespace {

struct PeakOptions {
  std::string device;
  double seconds = 1.0;
};

int runPeak(const PeakOptions& o) {
  auto choice = chooseDevice(o.device);
  cl::Context ctx(choice.device);
  const Peak p = measurePeak(ctx, o.seconds);
  nlohmann::json j = p.toJson();
  j["device"] = deviceJson(choice.device);
  j["benchmark"] = "peak";
  return printResult(j);
}

void addPeakOptions(CLI::App& sub, PeakOptions& o) {
  cli::addDeviceOption(sub, o.device);
  sub.add_option("--seconds", o.seconds, "time per probe")->check(CLI::PositiveNumber);
}

}  // namespace

CLPS_BENCH_COMMAND(peak, commandOf<PeakOptions>("peak",
                                                "FMA peak of the device (OpenCL) and the host (native loop), device "
                                                "bandwidth",
                                                addPeakOptions, runPeak));

}  // namespace clps::bench
