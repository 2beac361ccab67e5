// clps-bench ops: the network's memory-bound ops (max-pool, concatenation, ReLU's backward,
// heat-map loss and decoding, RMSprop) at the default model's shapes (w = 48, f = 16;
// docs/kernels.md) for each batch size given, each pass first checked against its reference
// (OpBench), with GB/s (compulsory traffic: every input read once, every output written once)
// against the device triad bandwidth measured in the same run.
#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include "clps/cli/app.hpp"
#include "clps/nn/model_config.hpp"
#include "clps/nn/op_cases.hpp"
#include "harness.hpp"

namespace clps::bench {
namespace {

void batch(OpBench& bench, int n) {
  const nn::ModelConfig model;  // the paper's defaults
  const int w = model.w, f = model.f;
  // Max-pool at the three encoder levels, the backward accumulating (into the skip gradient);
  // concatenation at the three decoder levels: [N][h][h][c] upsampled + [N][h][h][c] skip.
  for (int level = 0; level < model.levels; ++level) {
    const nn::ImageShape s{n, w >> level, w >> level, f << level};
    bench.run(nn::maxPoolCase(s), "maxpool2x2_");
    bench.run(nn::concatCase(s, s.c), "concat_");
  }
  // ReLU's backward at the largest U-Net activation [N][48][48][16]; the heat-map head [N][48][48].
  bench.run(nn::reluCase(static_cast<size_t>(n) * w * w * f), "relu_", {{"n", n}, {"h", w}, {"w", w}, {"c", f}});
  bench.run(nn::heatmapLossCase(n, w), "heatmap_");
  bench.run(nn::heatmapDecodeCase(n, w), "heatmap_");
}

struct Options {
  std::string device;
  double seconds = 0.5;
  std::vector<int> batches{64, 256};
};

int run(const Options& o) {
  auto choice = chooseDevice(o.device);
  cl::Context ctx(choice.device);
  const Peak peak = measurePeak(ctx, o.seconds);
  OpBench bench(ctx, peak, o.seconds, false, 5);
  for (int n : o.batches) batch(bench, n);
  bench.run(nn::rmspropCase(nn::ModelConfig{}.parameterCount()), "rmsprop_");
  return printResult(kernelBenchJson("ops", choice.device, bench, peak));
}

void addOptions(CLI::App& sub, Options& o) {
  cli::addDeviceOption(sub, o.device);
  sub.add_option("--seconds", o.seconds, "minimum time per measurement")->check(CLI::PositiveNumber);
  sub.add_option("--batch", o.batches, "batch sizes (default 64 256)")->check(CLI::PositiveNumber);
}

}  // namespace

CLPS_BENCH_COMMAND(ops, commandOf<Options>("ops",
                                           "memory-bound network ops (pool, concat, ReLU backward, heat-map "
                                           "loss/decode, RMSprop), checked, GB/s",
                                           addOptions, run));

}  // namespace clps::bench
