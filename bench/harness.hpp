// The benchmark harness of clps-bench. Each bench/*.cpp registers one subcommand with
// CLPS_BENCH_COMMAND; results are JSON on stdout (human notes go to stderr). Kernel benchmarks
// report time, GFLOP/s, GB/s and the fraction of the FMA peak measured in the same run.
#pragma once

#include <CLI/CLI.hpp>

#include <chrono>
#include <functional>
#include <nlohmann/json.hpp>
#include <random>
#include <string>
#include <vector>

#include "clps/nn/op.hpp"
#include "clps/runtime/context.hpp"

namespace clps::bench {

struct Command {
  std::string name, description;
  // Adds the subcommand's options to `sub` and returns the function to run after parsing.
  std::function<std::function<int()>(CLI::App& sub)> setup;
};
std::vector<Command>& commands();
struct Registrar {
  explicit Registrar(Command c) { commands().push_back(std::move(c)); }
};
#define CLPS_BENCH_COMMAND(id, ...) static ::clps::bench::Registrar clps_bench_registrar_##id{::clps::bench::Command{__VA_ARGS__}}

// Timing statistics over repetitions, in seconds.
struct Timing {
  double min = 0, median = 0, mean = 0;
  int reps = 0;
};
// Runs fn() once to warm up, then repeatedly until both minReps and minSeconds are reached
// (maxReps caps it). fn must block until its work is done (call ctx.finish()).
Timing timeIt(const std::function<void()>& fn, int minReps = 3, double minSeconds = 0.5, int maxReps = 1000);

// Measured peaks of the chosen device and of the host, in one run (bench/peak.cpp).
struct Peak {
  double deviceFmaGflops = 0;   // OpenCL fma_peak kernel
  double hostFmaGflops = 0;     // native vectorised C++ loop on all host threads
  double deviceTriadGBs = 0;    // OpenCL triad kernel
  double deviceCopyGBs = 0;     // OpenCL copy kernel
  int hostThreads = 0;
  nlohmann::json toJson() const;
};
Peak measurePeak(cl::Context& ctx, double secondsPerProbe = 0.5);

// The FMA probe (kernels/peak.cl, fma_peak), one launch of one length: what measurePeak times and
// what every fraction of peak divides by.
class FmaProbe {
 public:
  explicit FmaProbe(cl::Context& ctx);
  void run();                           // one launch, blocking
  double flop() const { return flop_; }  // per launch

 private:
  cl::Context& ctx_;
  cl::Kernel kernel_;
  cl::Buffer out_;
  size_t local_ = 16, global_ = 0;
  double flop_ = 0;
};

// CPU seconds of this process (PoCL's worker threads are its threads). The machine may be shared,
// and wall-clock speed on a loaded machine says more about the neighbours than about the kernel:
// FLOP per CPU-second of an op over that of the FMA probe is a fraction of peak that other
// processes disturb far less (they still share caches and memory bandwidth).
double processCpuSeconds();
// FLOP per CPU-second of fn (`flop` per call; fn blocks), best of `rounds` of at least minSeconds.
double flopPerCpuSecond(const std::function<void()>& fn, double flop, int rounds, double minSeconds);
// The FMA probe's FLOP per CPU-second, over about `seconds`.
double fmaPeakPerCpuSecond(cl::Context& ctx, double seconds);

// One kernel measurement. `flop` and `bytes` are per call (bytes: compulsory traffic, each
// input read once and each output written once).
struct KernelRecord {
  std::string name;
  nlohmann::json shape;
  double flop = 0, bytes = 0;
  Timing timing;
  nlohmann::json toJson(const Peak& peak) const;
};

nlohmann::json deviceJson(const cl::DeviceInfo& d);

// The checks that run before a kernel benchmark times its passes: each pass's output against the
// op's double reference (clps/nn/op.hpp: src/nn/<op>_ref.cpp), within the op tests' tolerances.
// A record's "reference_check" is the returned JSON (passed, elements, max_abs_error, the batch and
// the tolerance); any element outside tolerance or not finite throws clps::Error naming `what`,
// the count and the first mismatches, so clps-bench exits non-zero before timing anything.
nlohmann::json checkAgainstReference(const std::string& what, const std::vector<float>& got,
                                     const std::vector<double>& ref, nn::Tolerance tol);
// Uniform random values in [-scale, scale]: the checks' inputs.
std::vector<float> randomFloats(size_t count, std::mt19937& rng, float scale = 1.f);

// The references of an op with the three passes of clps/nn/op.hpp: forward(s, x, w),
// backwardData(s, dy, w), backwardWeights(s, x, dy), all in double.
template <class Shape>
struct PassReferences {
  using Fn = std::vector<double> (*)(const Shape&, const std::vector<double>&, const std::vector<double>&);
  Fn forward, backwardData, backwardWeights;
};

// `op`'s three passes at batch `n` (at most the batch it was built for) on random inputs against
// `refs` at that batch: {"forward": check, "backward_data": check, "backward_weights": check}.
template <class Op>
nlohmann::json checkPasses(cl::Context& ctx, Op& op, const PassReferences<typename Op::Shape>& refs,
                           const std::string& name, int n = 1) {
  auto s = op.shape();
  s.n = n;
  std::mt19937 rng(97);
  const auto x = randomFloats(s.inputCount(), rng), w = randomFloats(s.weightCount(), rng, 0.5f);
  const auto dy = randomFloats(s.outputCount(), rng);
  auto upload = [&](const std::vector<float>& v) {
    cl::Buffer b(ctx, v.size() * sizeof(float));
    b.write(v);
    return b;
  };
  const cl::Buffer bx = upload(x), bw = upload(w), bdy = upload(dy);
  cl::Buffer y(ctx, s.outputCount() * sizeof(float)), dx(ctx, s.inputCount() * sizeof(float));
  cl::Buffer dw(ctx, s.weightCount() * sizeof(float));
  op.forward(bx, bw, y, n);
  op.backwardData(bdy, bw, dx, n);
  op.backwardWeights(bx, bdy, dw, n);
  ctx.finish();
  const std::vector<double> xd(x.begin(), x.end()), wd(w.begin(), w.end()), dyd(dy.begin(), dy.end());
  nlohmann::json checks;
  checks[nn::convPassName(nn::ConvPass::Forward)] =
      checkAgainstReference(name + " forward", y.readAll<float>(), refs.forward(s, xd, wd), nn::kForwardTol);
  checks[nn::convPassName(nn::ConvPass::BackwardData)] = checkAgainstReference(
      name + " backward_data", dx.readAll<float>(), refs.backwardData(s, dyd, wd), nn::kBackwardTol);
  checks[nn::convPassName(nn::ConvPass::BackwardWeights)] = checkAgainstReference(
      name + " backward_weights", dw.readAll<float>(), refs.backwardWeights(s, xd, dyd), nn::kBackwardTol);
  for (auto& [pass, check] : checks.items()) check["n"] = n;
  return checks;
}

}  // namespace clps::bench
