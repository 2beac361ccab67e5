// clps-bench ops: the network's memory-bound ops (max-pool, concatenation, ReLU's backward, heat-map
// loss and decoding, RMSprop) at the default model's shapes (w = 48, f = 16; docs/kernels.md) for
// each batch size given, with GB/s (compulsory traffic: every input read once, every output
// written once) against the device triad bandwidth measured in the same run.
#include <iostream>

#include "clps/cli/app.hpp"
#include "clps/nn/activation.hpp"
#include "clps/nn/concat.hpp"
#include "clps/nn/heatmap.hpp"
#include "clps/nn/maxpool.hpp"
#include "clps/nn/model_config.hpp"
#include "clps/nn/rmsprop.hpp"
#include "harness.hpp"

namespace clps::bench {
namespace {

struct OpsBench {
  cl::Context& ctx;
  const Peak& peak;
  double seconds;
  nlohmann::json records = nlohmann::json::array();

  cl::Buffer zeros(size_t floats) {
    cl::Buffer b(ctx, std::max<size_t>(floats, 1) * sizeof(float));
    b.fillZero();
    return b;
  }

  void run(const std::string& name, nlohmann::json shape, double flop, double bytes, const std::function<void()>& enqueue) {
    KernelRecord r{name, std::move(shape), flop, bytes, {}};
    r.timing = timeIt([&] { enqueue(); ctx.finish(); }, 5, seconds);
    nlohmann::json j = r.toJson(peak);
    j["fraction_of_triad_bandwidth"] = peak.deviceTriadGBs > 0 ? j["gbs"].get<double>() / peak.deviceTriadGBs : 0.0;
    std::cerr << name << " " << j["shape"].dump() << ": " << j["time_ms_median"].get<double>() << " ms, "
              << j["gbs"].get<double>() << " GB/s\n";
    records.push_back(std::move(j));
  }

  void batch(int n) {
    const nn::ModelConfig model;  // the paper's defaults
    const int w = model.w, f = model.f;
    constexpr double kF = sizeof(float);
    // Max-pool at the three encoder levels; the backward pass accumulating (into the skip gradient).
    for (int level = 0; level < model.levels; ++level) {
      const nn::ImageShape s{n, w >> level, w >> level, f << level};
      nn::MaxPool2x2 pool(ctx, s);
      cl::Buffer x = zeros(s.count()), y = zeros(pool.outShape().count()), dx = zeros(s.count());
      const nlohmann::json shape = {{"n", n}, {"h", s.h}, {"w", s.w}, {"c", s.c}};
      const double in = s.count() * kF, out = pool.outShape().count() * kF;
      run("maxpool2x2_forward", shape, 0, in + out, [&] { pool.forward(x, y); });
      run("maxpool2x2_backward_accumulate", shape, 0, in + out + 2 * in, [&] { pool.backward(x, y, dx, true); });
    }
    // Concatenation at the three decoder levels: [N][h][h][c] upsampled + [N][h][h][c] skip.
    for (int level = model.levels - 1; level >= 0; --level) {
      const nn::ImageShape a{n, w >> level, w >> level, f << level};
      nn::ChannelConcat cat(ctx, a, a);
      cl::Buffer da = zeros(a.count()), db = zeros(a.count()), y = zeros(2 * a.count());
      const nlohmann::json shape = {{"n", n}, {"h", a.h}, {"w", a.w}, {"ca", a.c}, {"cb", a.c}};
      const double part = a.count() * kF;
      run("concat_forward", shape, 0, 4 * part, [&] { cat.forward(da, db, y); });
      run("concat_backward_accumulate_skip", shape, 0, 5 * part, [&] { cat.backward(y, da, db, true); });
    }
    // ReLU's backward at the largest U-Net activation [N][48][48][16].
    const size_t count = static_cast<size_t>(n) * w * w * f;
    const nlohmann::json shape = {{"n", n}, {"h", w}, {"w", w}, {"c", f}};
    {
      nn::Relu relu(ctx, count);
      cl::Buffer x = zeros(count), y = zeros(count), dx = zeros(count);
      run("relu_backward", shape, count, 3 * count * kF, [&] { relu.backward(y, x, dx); });
    }
    // Heat-map loss (target built on the device) and decoding, [N][48][48].
    {
      const size_t cells = static_cast<size_t>(n) * w * w;
      nn::HeatmapLoss loss(ctx, n, w);
      nn::HeatmapDecoder decoder(ctx, n, w);
      cl::Buffer pred = zeros(cells), grad = zeros(cells), normals = zeros(3 * n), decoded = zeros(3 * n);
      std::vector<float> up(3 * n, 0.0f);
      for (int k = 0; k < n; ++k) up[3 * k + 2] = 1.0f;
      normals.write(up);
      const nlohmann::json hshape = {{"n", n}, {"w", w}};
      run("heatmap_mse_loss_and_gradient", hshape, 0, 2 * cells * kF, [&] { loss.forwardBackward(pred, normals, grad); });
      run("heatmap_decode", hshape, 0, cells * kF, [&] { decoder.decode(pred, decoded); });
    }
  }

  void optimiser() {
    const size_t count = nn::ModelConfig{}.parameterCount();
    nn::RmsProp opt(ctx, count);
    cl::Buffer params = zeros(count), grads = zeros(count);
    // Reads params, grads, ms; writes params, ms.
    run("rmsprop_update", {{"parameters", count}}, 6.0 * count, 5.0 * count * sizeof(float),
        [&] { opt.step(params, grads, 1e-3f); });
  }
};

}  // namespace

CLPS_BENCH_COMMAND(ops, "ops", "memory-bound network ops (pool, concat, ReLU backward, heat-map loss/decode, RMSprop), GB/s",
                   [](CLI::App& sub) -> std::function<int()> {
                     auto device = std::make_shared<std::string>();
                     auto seconds = std::make_shared<double>(0.5);
                     auto batches = std::make_shared<std::vector<int>>(std::vector<int>{64, 256});
                     cli::addDeviceOption(sub, *device);
                     sub.add_option("--seconds", *seconds, "minimum time per measurement")->check(CLI::PositiveNumber);
                     sub.add_option("--batch", *batches, "batch sizes (default 64 256)")->check(CLI::PositiveNumber);
                     return [=] {
                       auto choice = cl::selectDevice(*device);
                       std::cerr << "device: [" << choice.device.index << "] " << choice.device.label() << " ("
                                 << choice.reason << ")\n";
                       cl::Context ctx(choice.device);
                       const Peak peak = measurePeak(ctx, *seconds);
                       OpsBench b{ctx, peak, *seconds};
                       nlohmann::json out = {{"benchmark", "ops"}, {"device", deviceJson(choice.device)}, {"peak", peak.toJson()}};
                       for (int n : *batches) {
                         b.batch(n);
                         out["batch_" + std::to_string(n)] = b.records;
                         b.records = nlohmann::json::array();
                       }
                       b.optimiser();
                       out["rmsprop"] = b.records;
                       std::cout << out.dump(2) << std::endl;
                       return 0;
                     };
                   });

}  // namespace clps::bench
