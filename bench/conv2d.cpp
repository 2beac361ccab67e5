// clps-bench conv2d: every distinct 3x3 convolution, transposed convolution and the final 1x1 of
// the U-Net (clps::nn::ModelConfig, default w = 48, f = 16), forward / backwardData /
// backwardWeights, at the chosen batch sizes, the shapes from clps/nn/layer_shapes.hpp; each pass
// is first checked against the op's reference at batch 1 (the record's "reference_check"); JSON
// records with the fraction of the FMA peak measured in the same run (measurePeak).
#include <algorithm>
#include <iostream>
#include <memory>
#include <random>
#include <set>
#include <tuple>

#include "clps/cli/app.hpp"
#include "clps/nn/conv2d.hpp"
#include "clps/nn/layer_shapes.hpp"
#include "clps/nn/model_config.hpp"
#include "clps/nn/transposed_conv2d.hpp"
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

cl::Buffer randomBuffer(cl::Context& ctx, size_t count, std::mt19937& rng) {
  cl::Buffer b(ctx, count * sizeof(float));
  b.write(randomFloats(count, rng));
  return b;
}

PassReferences<nn::Conv2dShape> referencesOf(const nn::Conv2d&) {
  return {nn::ref::conv2dForward, nn::ref::conv2dBackwardData, nn::ref::conv2dBackwardWeights};
}
PassReferences<nn::TransposedConv2dShape> referencesOf(const nn::TransposedConv2d&) {
  return {nn::ref::transposedConv2dForward, nn::ref::transposedConv2dBackwardData,
          nn::ref::transposedConv2dBackwardWeights};
}

// Checks the three passes of `op` (Conv2d or TransposedConv2d) against its references, then times
// them on random data.
template <typename Op>
void benchOp(cl::Context& ctx, Op& op, const std::string& family, const nn::LayerSpec& layer, const Options& o,
             const Peak& peak, double peakPerCpuSecond, nlohmann::json& records) {
  const auto& s = op.shape();
  const nlohmann::json checks = checkPasses(ctx, op, referencesOf(op), family + " " + layer.name);
  std::mt19937 rng(1234);
  cl::Buffer x = randomBuffer(ctx, s.inputCount(), rng), w = randomBuffer(ctx, s.weightCount(), rng);
  cl::Buffer dy = randomBuffer(ctx, s.outputCount(), rng);
  cl::Buffer y(ctx, s.outputCount() * sizeof(float)), dx(ctx, s.inputCount() * sizeof(float));
  cl::Buffer dw(ctx, s.weightCount() * sizeof(float));
  for (nn::ConvPass pass : {nn::ConvPass::Forward, nn::ConvPass::BackwardData, nn::ConvPass::BackwardWeights}) {
    std::function<void()> run;
    std::string options;
    switch (pass) {
      case nn::ConvPass::Forward:
        run = [&] { op.forward(x, w, y); };
        options = op.forwardOptions();
        break;
      case nn::ConvPass::BackwardData:
        run = [&] { op.backwardData(dy, w, dx); };
        options = op.backwardDataOptions();
        break;
      case nn::ConvPass::BackwardWeights:
        run = [&] { op.backwardWeights(x, dy, dw); };
        options = op.backwardWeightsOptions();
        break;
    }
    KernelRecord r;
    r.name = family + "_" + nn::convPassName(pass);
    r.shape = {{"layer", layer.name}, {"n", s.n}, {"h", s.h}, {"w", s.w}, {"cin", s.cin}, {"cout", s.cout},
               {"describe", s.describe()}};
    r.flop = s.flops(pass);
    r.bytes = s.bytes(pass);
    r.timing = timeIt([&] { run(), ctx.finish(); }, 3, o.seconds);
    auto j = r.toJson(peak);
    j["options"] = options;
    j["reference_check"] = checks[nn::convPassName(pass)];
    if (o.cpuTime)
      j["cpu_time_fraction_of_fma_peak"] =
          flopPerCpuSecond([&] { run(), ctx.finish(); }, r.flop, 3, o.seconds / 3) / peakPerCpuSecond;
    std::cerr << r.name << " " << s.describe() << ": " << j["gflops"].get<double>() << " GFLOP/s, "
              << j["fraction_of_fma_peak"].get<double>() << " of peak";
    if (o.cpuTime) std::cerr << ", by CPU time " << j["cpu_time_fraction_of_fma_peak"].get<double>();
    std::cerr << "\n";
    records.push_back(j);
  }
}

int run(const Options& o) {
  auto choice = cl::selectDevice(o.device);
  std::cerr << "device: [" << choice.device.index << "] " << choice.device.label() << " (" << choice.reason << ")\n";
  cl::Context ctx(choice.device);
  const Peak peak = measurePeak(ctx);
  std::cerr << "FMA peak " << peak.deviceFmaGflops << " GFLOP/s\n";
  // The CPU-time fraction (harness.hpp, processCpuSeconds) divides by the same probe.
  const double peakPerCpuSecond = fmaPeakPerCpuSecond(ctx, 0.6);
  nn::ModelConfig config;
  config.f = o.f;
  config.w = o.w;
  config.validate();

  nlohmann::json records = nlohmann::json::array();
  for (int batch : o.batches) {
    std::set<std::tuple<int, int, int, int, int, bool>> seen;  // kind, cin, cout, size, kernel, relu
    for (const auto& layer : config.layers()) {
      const bool conv = layer.kind == nn::LayerKind::Conv3x3 || layer.kind == nn::LayerKind::Conv1x1;
      if (!conv && layer.kind != nn::LayerKind::TransposedConv3x3) continue;
      if (!o.filter.empty() && layer.name.find(o.filter) == std::string::npos) continue;
      if (!seen.insert({int(layer.kind), layer.cin, layer.cout, layer.outSize, layer.kernel, layer.relu}).second)
        continue;
      if (conv) {
        nn::Conv2d op(ctx, nn::conv2dShape(layer, batch));
        benchOp(ctx, op, layer.kernel == 3 ? "conv2d_3x3" : "conv2d_1x1", layer, o, peak, peakPerCpuSecond, records);
      } else {
        nn::TransposedConv2d op(ctx, nn::transposedConv2dShape(layer, batch));
        benchOp(ctx, op, "tconv2d_3x3_s2", layer, o, peak, peakPerCpuSecond, records);
      }
    }
  }
  // Summary: the weakest 3x3 convolution pass (the tuning target is >= 0.5 of peak).
  double worst3x3 = 1e9, worstCpuTime = 1e9;
  for (const auto& r : records)
    if (r["name"].get<std::string>().rfind("conv2d_3x3", 0) == 0) {
      worst3x3 = std::min(worst3x3, r["fraction_of_fma_peak"].get<double>());
      if (r.contains("cpu_time_fraction_of_fma_peak"))
        worstCpuTime = std::min(worstCpuTime, r["cpu_time_fraction_of_fma_peak"].get<double>());
    }
  nlohmann::json out = {{"benchmark", "conv2d"},
                        {"device", deviceJson(choice.device)},
                        {"peak", peak.toJson()},
                        {"model", config.describe()},
                        {"flop_counting", "nominal: 2*N*H*W*K*K*Cin*Cout per pass (zero-padding taps included)"},
                        {"records", records}};
  if (worst3x3 < 1e9) out["min_fraction_of_fma_peak_3x3"] = worst3x3;
  if (worstCpuTime < 1e9) out["min_cpu_time_fraction_of_fma_peak_3x3"] = worstCpuTime;
  std::cout << out.dump(2) << std::endl;
  return 0;
}

}  // namespace

CLPS_BENCH_COMMAND(conv2d, "conv2d",
                   "U-Net 2D convolutions, transposed convolutions and the final 1x1: forward, backward data, "
                   "backward weights",
                   [](CLI::App& sub) -> std::function<int()> {
                     auto o = std::make_shared<Options>();
                     cli::addDeviceOption(sub, o->device);
                     sub.add_option("--batch", o->batches, "batch sizes (default 64; e.g. --batch 64 256)");
                     sub.add_option("--seconds", o->seconds, "time per measurement")->check(CLI::PositiveNumber);
                     sub.add_option("--filter", o->filter, "only layers whose name contains this (e.g. bott)");
                     sub.add_flag("!--no-cpu-time", o->cpuTime, "skip the CPU-time fraction of peak");
                     sub.add_option("--f", o->f, "base channel count of the model");
                     sub.add_option("--w", o->w, "observation-map size of the model");
                     return [o] { return run(*o); };
                   });

}  // namespace clps::bench
