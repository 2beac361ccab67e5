// The benchmark harness of clps-bench. Each bench/*.cpp registers one subcommand with
// CLPS_BENCH_COMMAND; results are JSON on stdout (human notes go to stderr). Kernel benchmarks
// report time, GFLOP/s, GB/s and the fraction of the FMA peak measured in the same run.
#pragma once

#include <CLI/CLI.hpp>

#include <chrono>
#include <functional>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "clps/nn/op_case.hpp"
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

// --conv of train-step and infer: "direct", "winograd" or "auto", optionally followed by kernel
// parameters applied after it, comma-separated ("auto,winograd.backward_weights_tile=4": one
// table entry against the row in the same run). The context's overrides; throws clps::Error.
std::string benchConvOverrides(const std::string& conv);
// The option's check.
CLI::Validator benchConvValidator();

// The kernel benchmarks' one way of checking and timing an op (conv2d, conv4d, ops): every pass
// of an op case (clps/nn/op_cases.hpp) is first checked against its reference by the op tests'
// checker (nn::checkOpCase, canaries included) at batch 1 (at the built batch for an op without
// a call batch); a failure throws clps::Error naming the pass and the first mismatches, so
// clps-bench exits non-zero before timing anything. Then each pass is timed on fixed inputs and
// gives one record: KernelRecord's fields, the pass's kernel options, its "reference_check",
// "fraction_of_triad_bandwidth" and, when the flop count is not zero and cpuTime is set,
// "cpu_time_fraction_of_fma_peak" (flopPerCpuSecond over fmaPeakPerCpuSecond).
class OpBench {
 public:
  OpBench(cl::Context& ctx, const Peak& peak, double seconds, bool cpuTime, int minReps = 3);
  // Records named `prefix` + the pass's name, their shape the case's with `extraShape` added.
  void run(const nn::OpCase& c, const std::string& prefix, const nlohmann::json& extraShape = nlohmann::json::object());
  const nlohmann::json& records() const { return records_; }
  double peakPerCpuSecond() const { return peakPerCpuSecond_; }

 private:
  cl::Context& ctx_;
  const Peak& peak_;
  double seconds_;
  int minReps_;
  double peakPerCpuSecond_ = 0;  // 0: no CPU-time fraction
  nlohmann::json records_ = nlohmann::json::array();
};

// The JSON every kernel benchmark prints: {"benchmark", "device", "peak", "records"} and `extra`.
nlohmann::json kernelBenchJson(const std::string& benchmark, const cl::DeviceInfo& device, const OpBench& bench,
                               const Peak& peak, const nlohmann::json& extra = nlohmann::json::object());

}  // namespace clps::bench
