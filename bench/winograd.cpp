// clps-bench winograd: every distinct 3x3 'same' convolution of the U-Net (the shapes of
// clps/nn/layer_shapes.hpp), forward and backwardData, by the direct kernels and by Winograd's
// F(2x2, 3x3) and F(4x4, 3x3), side by side in one run (one context per algorithm, the
// winograd.* entries forced): each Winograd pass first checked against the double reference at
// batch 1 within detail::winogradTolerance, then the medians and their ratios. GFLOP/s count the
// direct algorithm's operations, so a Winograd pass's fraction of the FMA peak may exceed 1.
#include <iostream>
#include <memory>
#include <random>
#include <set>
#include <tuple>

#include "clps/cli/app.hpp"
#include "clps/nn/conv2d.hpp"
#include "clps/nn/layer_shapes.hpp"
#include "clps/nn/model_config.hpp"
#include "clps/nn/op_cases.hpp"
#include "clps/runtime/error.hpp"
#include "harness.hpp"

namespace clps::bench {
namespace {

std::vector<float> randomFloats(size_t count, std::mt19937& rng, float scale = 1.f) {
  std::uniform_real_distribution<float> u(-scale, scale);
  std::vector<float> v(count);
  for (auto& x : v) x = u(rng);
  return v;
}

struct WinogradOptions {
  std::string device;
  int batch = 128, w = 32, f = 16;
  double seconds = 0.4;
  std::vector<int> tiles{2, 4};
  std::string filter;
  bool check = true;
};

std::string forcing(int tile) {
  const std::string t = std::to_string(tile);
  return "winograd.forward_tile=" + t + " winograd.backward_data_tile=" + t + " winograd.backward_weights_tile=" + t +
         " winograd.min_channels=1 winograd.min_side=1 winograd.weights_min_side=1 winograd.f4_min_side=1";
}

int runWinograd(const WinogradOptions& o) {
  auto choice = cl::selectDevice(o.device);
  std::cerr << "device: [" << choice.device.index << "] " << choice.device.label() << " (" << choice.reason << ")\n";
  cl::Context direct(choice.device, forcing(0));
  std::vector<std::unique_ptr<cl::Context>> contexts;
  for (int t : o.tiles) contexts.push_back(std::make_unique<cl::Context>(choice.device, forcing(t)));
  const Peak peak = measurePeak(direct, 0.5);
  nn::ModelConfig config;
  config.w = o.w;
  config.f = o.f;
  config.validate();
  std::mt19937 rng(1234);
  nlohmann::json records = nlohmann::json::array();
  std::set<std::tuple<int, int, int, bool>> seen;
  double directTotal = 0;
  std::vector<double> winogradTotal(o.tiles.size(), 0.0);
  for (const auto& layer : config.layers()) {
    if (layer.kind != nn::LayerKind::Conv3x3) continue;
    if (!o.filter.empty() && layer.name.find(o.filter) == std::string::npos) continue;
    if (!seen.insert({layer.cin, layer.cout, layer.outSize, layer.relu}).second) continue;
    const nn::Conv2dShape s = nn::conv2dShape(layer, o.batch);
    for (nn::ConvPass pass : {nn::ConvPass::Forward, nn::ConvPass::BackwardData, nn::ConvPass::BackwardWeights}) {
      const bool fwd = pass == nn::ConvPass::Forward, weightsPass = pass == nn::ConvPass::BackwardWeights;
      double cpuSeconds = 0;  // of the last timeOn, per call: the least disturbed by other processes
      auto timeOn = [&](cl::Context& ctx) {
        nn::Conv2d op(ctx, s);
        const size_t in = fwd || weightsPass ? s.inputCount() : s.outputCount();
        const size_t second = weightsPass ? s.outputCount() : s.weightCount();
        const size_t out = fwd ? s.outputCount() : weightsPass ? s.weightCount() : s.inputCount();
        cl::Buffer a(ctx, in * sizeof(float)), w(ctx, second * sizeof(float)), b(ctx, out * sizeof(float));
        a.write(randomFloats(in, rng));
        w.write(randomFloats(second, rng, weightsPass ? 1.f : 0.2f));
        auto run = [&] {
          fwd ? op.forward(a, w, b) : weightsPass ? op.backwardWeights(a, w, b) : op.backwardData(a, w, b);
        };
        const Timing t = timeIt([&] { run(), ctx.finish(); }, 3, o.seconds);
        cpuSeconds = 1.0 / flopPerCpuSecond([&] { run(), ctx.finish(); }, 1.0, 3, o.seconds / 3);
        return t;
      };
      nlohmann::json r{{"layer", layer.name}, {"pass", nn::convPassName(pass)}, {"describe", s.describe()}};
      const double flop = s.flops(pass);
      // Medians, and minima (less disturbed on a shared machine).
      const Timing direct_ = timeOn(direct);
      const double td = direct_.median;
      directTotal += td;
      r["direct_ms"] = td * 1e3;
      r["direct_min_ms"] = direct_.min * 1e3;
      const double directCpu = cpuSeconds;
      r["direct_cpu_ms"] = directCpu * 1e3;
      r["direct_fraction_of_fma_peak"] = flop / td * 1e-9 / peak.deviceFmaGflops;
      for (size_t i = 0; i < o.tiles.size(); ++i) {
        cl::Context& ctx = *contexts[i];
        const std::string key = "winograd_f" + std::to_string(o.tiles[i]);
        // The check at batch 1 (the op checker, canaries included), within the Winograd tolerance.
        if (o.check) {
          nn::Conv2dShape one = s;
          one.n = 1;
          const nn::OpCheck check = nn::checkOpCase(ctx, nn::winogradConv2dCase(one, o.tiles[i]), 1, 97);
          if (!check.passed()) throw Error(layer.name + " " + key + ": " + check.failures());
          r[key + "_reference_check"] = check.toJson()[nn::convPassName(pass)];
        }
        const Timing wt = timeOn(ctx);
        const double tw = wt.median;
        winogradTotal[i] += tw;
        r[key + "_ms"] = tw * 1e3;
        r[key + "_min_ms"] = wt.min * 1e3;
        r[key + "_speedup"] = td / tw;
        r[key + "_speedup_of_minima"] = direct_.min / wt.min;
        r[key + "_cpu_ms"] = cpuSeconds * 1e3;
        r[key + "_speedup_by_cpu_time"] = directCpu / cpuSeconds;
        r[key + "_effective_fraction_of_fma_peak"] = flop / tw * 1e-9 / peak.deviceFmaGflops;
      }
      std::cerr << r.dump() << "\n";
      records.push_back(r);
    }
  }
  nlohmann::json totals{{"direct_ms", directTotal * 1e3}};
  for (size_t i = 0; i < o.tiles.size(); ++i) {
    const std::string key = "winograd_f" + std::to_string(o.tiles[i]);
    totals[key + "_ms"] = winogradTotal[i] * 1e3;
    totals[key + "_speedup"] = directTotal / winogradTotal[i];
  }
  nlohmann::json out{{"benchmark", "winograd"},
                     {"device", deviceJson(choice.device)},
                     {"peak", peak.toJson()},
                     {"model", config.describe()},
                     {"batch", o.batch},
                     {"flop_counting",
                      "the direct algorithm's: 2*N*H*W*9*Cin*Cout per pass; a Winograd fraction of the FMA peak "
                      "over 1 is the multiplications saved"},
                     {"records", records},
                     {"totals_distinct_layers", totals}};
  std::cout << out.dump(2) << std::endl;
  return 0;
}

}  // namespace

CLPS_BENCH_COMMAND(winograd, "winograd",
                   "U-Net 3x3 convolutions, forward, backward data and backward weights: direct against Winograd F(2x2) and F(4x4)",
                   [](CLI::App& sub) -> std::function<int()> {
                     auto o = std::make_shared<WinogradOptions>();
                     cli::addDeviceOption(sub, o->device);
                     sub.add_option("--batch", o->batch, "batch size")->check(CLI::PositiveNumber);
                     sub.add_option("--seconds", o->seconds, "time per measurement")->check(CLI::PositiveNumber);
                     sub.add_option("--tile", o->tiles, "Winograd output tiles to time (2, 4)");
                     sub.add_option("--filter", o->filter, "only layers whose name contains this");
                     sub.add_flag("!--no-check", o->check,
                                  "skip the reference checks (timing kernel variants through CLPS_KERNEL_DIR)");
                     sub.add_option("--w", o->w, "observation-map size of the model");
                     sub.add_option("--f", o->f, "base channel count of the model");
                     return [o] { return runWinograd(*o); };
                   });

}  // namespace clps::bench
