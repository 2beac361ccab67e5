// clps-bench conv2d: every distinct 3x3 convolution, transposed convolution and the final 1x1 of
// the U-Net (clps::nn::ModelConfig, default w = 48, f = 16), forward / backwardData /
// backwardWeights, at the chosen batch sizes, the shapes from clps/nn/layer_shapes.hpp; each pass
// is first checked against the op's reference at batch 1 (OpBench: the record's "reference_check");
// JSON records with the fraction of the FMA peak measured in the same run (measurePeak).
#include <algorithm>
#include <iostream>
#include <memory>
#include <set>
#include <tuple>

#include "clps/cli/app.hpp"
#include "clps/nn/layer_shapes.hpp"
#include "clps/nn/model_config.hpp"
#include "clps/nn/op_cases.hpp"
#include "harness.hpp"

namespace clps::bench {
namespace {

struct Options {
  std::string device;
  std::vector<int> batches{64};
  double seconds = 0.4;
  std::string filter;  // only layers whose name contains this
  int f = 16, w = 48;
  bool cpuTime = true;  // also report cpu_time_fraction_of_fma_peak
};

int run(const Options& o) {
  auto choice = chooseDevice(o.device);
  cl::Context ctx(choice.device);
  const Peak peak = measurePeak(ctx);
  std::cerr << "FMA peak " << peak.deviceFmaGflops << " GFLOP/s\n";
  nn::ModelConfig config;
  config.f = o.f;
  config.w = o.w;
  config.validate();
  OpBench bench(ctx, peak, o.seconds, o.cpuTime);
  for (int batch : o.batches) {
    std::set<std::tuple<int, int, int, int, int, bool>> seen;  // kind, cin, cout, size, kernel, relu
    for (const auto& layer : config.layers()) {
      const bool conv = layer.kind == nn::LayerKind::Conv3x3 || layer.kind == nn::LayerKind::Conv1x1;
      if (!conv && layer.kind != nn::LayerKind::TransposedConv3x3) continue;
      if (!o.filter.empty() && layer.name.find(o.filter) == std::string::npos) continue;
      if (!seen.insert({int(layer.kind), layer.cin, layer.cout, layer.outSize, layer.kernel, layer.relu}).second)
        continue;
      const nn::OpCase c = nn::layerCase(layer, batch);
      bench.run(c, c.family + "_", {{"layer", layer.name}});
    }
  }
  // Summary: the weakest 3x3 convolution pass (the tuning target is >= 0.5 of peak).
  double worst3x3 = 1e9, worstCpuTime = 1e9;
  for (const auto& r : bench.records())
    if (r["name"].get<std::string>().rfind("conv2d_3x3", 0) == 0) {
      worst3x3 = std::min(worst3x3, r["fraction_of_fma_peak"].get<double>());
      if (r.contains("cpu_time_fraction_of_fma_peak"))
        worstCpuTime = std::min(worstCpuTime, r["cpu_time_fraction_of_fma_peak"].get<double>());
    }
  nlohmann::json extra = {{"model", config.describe()},
                          {"flop_counting", "nominal: 2*N*H*W*K*K*Cin*Cout per pass (zero-padding taps included)"}};
  if (worst3x3 < 1e9) extra["min_fraction_of_fma_peak_3x3"] = worst3x3;
  if (worstCpuTime < 1e9) extra["min_cpu_time_fraction_of_fma_peak_3x3"] = worstCpuTime;
  return printResult(kernelBenchJson("conv2d", choice.device, bench, peak, extra));
}

void addOptions(CLI::App& sub, Options& o) {
  cli::addDeviceOption(sub, o.device);
  sub.add_option("--batch", o.batches, "batch sizes (default 64; e.g. --batch 64 256)");
  sub.add_option("--seconds", o.seconds, "time per measurement")->check(CLI::PositiveNumber);
  sub.add_option("--filter", o.filter, "only layers whose name contains this (e.g. bott)");
  sub.add_flag("!--no-cpu-time", o.cpuTime, "skip the CPU-time fraction of peak");
  sub.add_option("--f", o.f, "base channel count of the model");
  sub.add_option("--w", o.w, "observation-map size of the model");
}

}  // namespace

CLPS_BENCH_COMMAND(
    conv2d,
    commandOf<Options>("conv2d",
                       "U-Net 2D convolutions, transposed convolutions and the final 1x1: forward, backward data, "
                       "backward weights",
                       addOptions, run));

}  // namespace clps::bench
