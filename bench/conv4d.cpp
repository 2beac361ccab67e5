// clps-bench conv4d: the separable 4D convolution's kernels at the model's shapes
// (clps/nn/layer_shapes.hpp; default w = 48, b = 5, f = 16) for each batch asked: the photometric
// and spatial convolutions (forward and both backward passes) and the fused form each pair runs
// in training (Front4d::pairForm: the first pair fused, a pair at one output position combined);
// then the forward passes of the fully-convolutional tile inference runs (N = 1, 34 x 34 spatial).
// Each pass is first checked against its op's reference (OpBench: the record's
// "reference_check"): at batch 1 for the batched records; for the tile, on its first output row.
// JSON on stdout with the FMA peak of the same run.

#include <iostream>
#include <memory>

#include "clps/cli/app.hpp"
#include "clps/nn/layer_shapes.hpp"
#include "clps/nn/model_config.hpp"
#include "clps/nn/op_cases.hpp"
#include "clps/nn/unet4d.hpp"
#include "harness.hpp"

namespace clps::bench {
namespace {

struct Options {
  std::string device;
  std::vector<int> batches{64, 256};
  int w = 48, b = 5, f = 16, tile = 34;
  double seconds = 0.5;
  bool backward = true;
  std::string only;  // run only the layers whose name contains this
  double peakSeconds = 0.5;
};

int run(const Options& o) {
  auto choice = chooseDevice(o.device);
  cl::Context ctx(choice.device);
  const Peak peak = measurePeak(ctx, o.peakSeconds);
  std::cerr << "FMA peak: " << peak.deviceFmaGflops << " GFLOP/s\n";
  nn::ModelConfig config;
  config.w = o.w;
  config.b = o.b;
  config.f = o.f;
  config.validate();
  OpBench bench(ctx, peak, o.seconds, true);
  // Each pass of `c` unless --only rules out `name`; forward only with --no-backward.
  auto record = [&](nn::OpCase c, const std::string& name, bool tile) {
    if (name.find(o.only) == std::string::npos) return;
    if (!o.backward) c = nn::firstPasses(std::move(c), 1);
    bench.run(c, name + ".", {{"layer", name.substr(name.find('.') + 1)}, {"tile", tile}});
  };
  // The separable 4D pairs of the model, in order: (conv{k}_obs, conv{k}_spatial).
  std::vector<std::pair<nn::LayerSpec, nn::LayerSpec>> pairs;
  const auto layers = config.layers();
  for (size_t i = 0; i + 1 < layers.size(); ++i)
    if (layers[i].kind == nn::LayerKind::PhotometricConv) pairs.emplace_back(layers[i], layers[i + 1]);
  // Batched records at each batch: both ops of every pair and the fused form the network runs in
  // training (Front4d::pairForm); then the forward passes of the fully-convolutional tile.
  for (int n : o.batches)
    for (int k = 0, side = config.b; k < static_cast<int>(pairs.size()); ++k, side -= 2) {
      const auto& [photometric, spatial] = pairs[k];
      const std::string tag = "n" + std::to_string(n) + ".";
      record(nn::layerCase(photometric, n), tag + photometric.name, false);
      record(nn::layerCase(spatial, n), tag + spatial.name, false);
      for (const auto& c : nn::fusedPairCases(photometric, spatial, n, side, true))
        record(c, tag + "conv" + std::to_string(k + 1) + "_" + c.family.substr(c.family.find('_') + 1), false);
    }
  if (o.tile >= config.b)
    for (int k = 0, side = o.tile; k < static_cast<int>(pairs.size()); ++k, side -= 2) {
      const auto& [photometric, spatial] = pairs[k];
      record(nn::tileForwardCase(nn::photometricConvShape(photometric, 1, side)), "tile." + photometric.name, true);
      record(nn::tileForwardCase(nn::spatialConvShape(spatial, 1, side)), "tile." + spatial.name, true);
      if (nn::Front4d::pairForm(photometric, side) == nn::Front4d::PairForm::Fused)
        record(nn::tileForwardCase(nn::fusedConv4dShape(photometric, spatial, 1, side)),
               "tile.conv" + std::to_string(k + 1) + "_fused", true);
    }
  return printResult(kernelBenchJson("conv4d", choice.device, bench, peak, {{"model", config.describe()}}));
}

void addOptions(CLI::App& sub, Options& o) {
  cli::addDeviceOption(sub, o.device);
  sub.add_option("--batch", o.batches, "batch sizes (default 64 256)");
  sub.add_option("--w", o.w, "observation-map width")->check(CLI::PositiveNumber);
  sub.add_option("--b", o.b, "spatial patch size")->check(CLI::Range(5, 64));
  sub.add_option("--f", o.f, "channels")->check(CLI::PositiveNumber);
  sub.add_option("--tile", o.tile, "spatial extent of the fully-convolutional tile (0: skip)")
      ->check(CLI::Range(0, 1024));
  sub.add_option("--seconds", o.seconds, "minimum time per measurement")->check(CLI::PositiveNumber);
  sub.add_option("--only", o.only, "only the layers whose name contains this (e.g. n64.conv2_obs)");
  sub.add_option("--peak-seconds", o.peakSeconds, "time per peak probe")->check(CLI::PositiveNumber);
  sub.add_flag("!--no-backward", o.backward, "forward passes only");
}

}  // namespace

CLPS_BENCH_COMMAND(
    conv4d, commandOf<Options>(
                "conv4d",
                "photometric and spatial convolutions of the 4D part (fwd, bwd data, bwd weights) at the model's "
                "shapes, and the fully-convolutional tile forward",
                addOptions, run));

}  // namespace clps::bench
