// clps-bench conv4d: the separable 4D convolution's kernels (photometric and spatial
// convolutions, forward and both backward passes, and the fused forward of the two) at the
// default model's shapes (w = 48, b = 5, f = 16) for each batch asked, and the forward passes of
// the fully-convolutional tile shape (N = 1, 34 x 34 spatial, w = 48) of issue 6. JSON on stdout
// with the FMA peak of the same run.

#include <iostream>
#include <memory>
#include <sstream>

#include "clps/cli/app.hpp"
#include "clps/nn/photometric_conv.hpp"
#include "clps/nn/conv4d_fused.hpp"
#include "clps/nn/spatial_conv.hpp"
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

// Device buffers holding small non-zero values (no denormals, no NaN).
cl::Buffer filled(cl::Context& ctx, size_t count, float value) {
  cl::Buffer buf(ctx, count * sizeof(float));
  std::vector<float> host(count);
  for (size_t i = 0; i < count; ++i) host[i] = value * static_cast<float>(1 + (i * 7919) % 13) / 13.0f;
  buf.write(host);
  return buf;
}

nlohmann::json shapeJson(const nn::PhotometricConvShape& s) {
  return {{"op", "photometric_conv"}, {"n", s.n}, {"bh", s.bh}, {"bw", s.bw}, {"w", s.w}, {"cin", s.cin}, {"cout", s.cout}};
}
nlohmann::json shapeJson(const nn::SpatialConvShape& s) {
  return {{"op", "spatial_conv"}, {"n", s.n},       {"bh", s.bh},     {"bw", s.bw}, {"w", s.w},
          {"cin", s.cin},         {"cout", s.cout}, {"relu", s.relu}};
}

// Where the records of one run go: the records and, per record, the share of the cores this
// process got while it was timed and its FLOP per CPU-second.
struct Records {
  std::vector<KernelRecord> records;
  std::vector<double> utilisations;  // per record: CPU cores this process used while timed
  std::vector<double> perCpu;        // per record: GFLOP per CPU-second of this process
};

// Times `enqueue` (plus a finish) and appends its record.
void measure(cl::Context& ctx, KernelRecord r, const std::function<void()>& enqueue, double seconds, Records& out) {
  const double cpu0 = processCpuSeconds();
  const auto wall0 = std::chrono::steady_clock::now();
  r.timing = timeIt(
      [&] {
        enqueue();
        ctx.finish();
      },
      3, seconds);
  // On a shared machine, the share of the cores this process got while it was timed: FLOP per
  // CPU-second (gflops / utilisation) is then a load-independent figure for tuning.
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  const double cpu = processCpuSeconds() - cpu0;
  const double utilisation = cpu / wall;
  out.perCpu.push_back(r.flop * (r.timing.reps + 1) / cpu * 1e-9);  // timeIt runs one warm-up call
  std::cerr << r.name << ": " << r.timing.median * 1e3 << " ms, " << r.flop / r.timing.median * 1e-9
            << " GFLOP/s (best " << r.flop / r.timing.min * 1e-9 << "), process CPU utilisation " << utilisation << "\n";
  out.records.push_back(r);
  out.utilisations.push_back(utilisation);
}

KernelRecord makeRecord(const std::string& name, const nlohmann::json& shape, double flop, double bytes) {
  KernelRecord r;
  r.name = name;
  r.shape = shape;
  r.flop = flop;
  r.bytes = bytes;
  return r;
}

// Times the passes of one layer (Layer: PhotometricConv or SpatialConv) and appends records.
template <typename Layer>
void benchLayer(cl::Context& ctx, const std::string& name, const typename Layer::Shape& s, bool backward,
                double seconds, const std::string& only, Records& out) {
  if (name.find(only) == std::string::npos) return;
  Layer layer(ctx, s);
  cl::Buffer x = filled(ctx, s.inputCount(), 0.5f), w = filled(ctx, s.weightCount(), 0.1f);
  cl::Buffer y(ctx, s.outputCount() * sizeof(float));
  auto record = [&](const std::string& pass, const std::function<void()>& enqueue) {
    measure(ctx, makeRecord(name + "." + pass, shapeJson(s), s.flops(), s.bytes()), enqueue, seconds, out);
  };
  record("forward", [&] { layer.forward(x, w, y); });
  if (!backward) return;
  cl::Buffer dy = filled(ctx, s.outputCount(), 0.25f), dw(ctx, s.weightCount() * sizeof(float));
  // y is released before dx is allocated: at batch 256 these tensors are up to 1 GB each.
  cl::Buffer dx(ctx, s.inputCount() * sizeof(float));
  y = cl::Buffer();
  record("backward_data", [&] { layer.backwardData(dy, w, dx); });
  record("backward_weights", [&] { layer.backwardWeights(x, dy, dw); });
}

nlohmann::json shapeJson(const nn::FusedConv4dShape& s) {
  return {{"op", "conv4d_fused"}, {"n", s.n},     {"bh", s.bh},     {"bw", s.bw},     {"w", s.w},
          {"cin", s.cin},         {"f", s.f},     {"cout", s.cout}, {"relu", s.relu}};
}

// The fused photometric + spatial forward (training and inference) and, for the first
// convolution (cin = 1) with `backward`, its backward of training: both weight gradients from the
// correlations of x with dy. FLOP are the multiply-adds each does; in the shape, "nominal_flop"
// holds the two ops' forward and "replaced_flop" the three passes the backward replaces (the
// spatial weight gradient from z, the spatial backwardData, the photometric weight gradient of dz).
void benchFused(cl::Context& ctx, const std::string& name, const nn::FusedConv4dShape& s, bool backward, double seconds,
                const std::string& only, Records& out) {
  if (name.find(only) == std::string::npos) return;
  nn::FusedConv4d fused(ctx, s);
  cl::Buffer x = filled(ctx, s.photometric().inputCount(), 0.5f);
  cl::Buffer wo = filled(ctx, s.photometric().weightCount(), 0.1f), ws = filled(ctx, s.spatial().weightCount(), 0.1f);
  cl::Buffer y(ctx, s.spatial().outputCount() * sizeof(float));
  nlohmann::json forwardShape = shapeJson(s);
  forwardShape["nominal_flop"] = s.flops();  // the two ops'; the cin = 1 path does fewer
  measure(ctx, makeRecord(name + ".forward", forwardShape, fused.flops(), s.bytes()),
          [&] { fused.forward(x, wo, ws, y); }, seconds, out);
  if (!backward || s.cin != 1) return;
  nn::FirstConv4dBackward first(ctx, s);
  cl::Buffer dy = filled(ctx, s.spatial().outputCount(), 0.25f), dwo(ctx, s.photometric().weightCount() * sizeof(float));
  cl::Buffer dws(ctx, s.spatial().weightCount() * sizeof(float));
  nlohmann::json shape = shapeJson(s);
  shape["replaced_flop"] = first.replacedFlops();
  measure(ctx, makeRecord(name + ".backward_first", shape, first.flops(), first.bytes()),
          [&] { first.backward(x, dy, wo, ws, dwo, dws); }, seconds, out);
}

int run(const Options& o) {
  auto choice = cl::selectDevice(o.device);
  std::cerr << "device: [" << choice.device.index << "] " << choice.device.label() << " (" << choice.reason << ")\n";
  cl::Context ctx(choice.device);
  const Peak peak = measurePeak(ctx, o.peakSeconds);
  const double peakPerCpu = fmaPeakPerCpuSecond(ctx, o.peakSeconds) * 1e-9;  // GFLOP per CPU-second
  std::cerr << "FMA peak: " << peak.deviceFmaGflops << " GFLOP/s, " << peakPerCpu << " GFLOP per CPU-second\n";
  Records out;
  const int b2 = o.b - 2;
  for (int n : o.batches) {
    const std::string tag = "n" + std::to_string(n) + ".";
    benchLayer<nn::PhotometricConv>(ctx, tag + "conv1_obs", {n, o.b, o.b, o.w, 1, o.f}, o.backward, o.seconds, o.only, out);
    benchLayer<nn::SpatialConv>(ctx, tag + "conv1_spatial", {n, o.b, o.b, o.w, o.f, o.f, true}, o.backward, o.seconds, o.only, out);
    benchLayer<nn::PhotometricConv>(ctx, tag + "conv2_obs", {n, b2, b2, o.w, o.f, o.f}, o.backward, o.seconds, o.only, out);
    benchLayer<nn::SpatialConv>(ctx, tag + "conv2_spatial", {n, b2, b2, o.w, o.f, o.f, true}, o.backward, o.seconds, o.only, out);
    benchFused(ctx, tag + "conv1_fused", {n, o.b, o.b, o.w, 1, o.f, o.f, true}, o.backward, o.seconds, o.only, out);
    benchFused(ctx, tag + "conv2_fused", {n, b2, b2, o.w, o.f, o.f, o.f, true}, false, o.seconds, o.only, out);
  }
  if (o.tile >= 5) {  // fully-convolutional tile: forward only
    const int t = o.tile;
    benchLayer<nn::PhotometricConv>(ctx, "tile.conv1_obs", {1, t, t, o.w, 1, o.f}, false, o.seconds, o.only, out);
    benchLayer<nn::SpatialConv>(ctx, "tile.conv1_spatial", {1, t, t, o.w, o.f, o.f, true}, false, o.seconds, o.only, out);
    benchLayer<nn::PhotometricConv>(ctx, "tile.conv2_obs", {1, t - 2, t - 2, o.w, o.f, o.f}, false, o.seconds, o.only, out);
    benchLayer<nn::SpatialConv>(ctx, "tile.conv2_spatial", {1, t - 2, t - 2, o.w, o.f, o.f, true}, false, o.seconds, o.only, out);
    benchFused(ctx, "tile.conv1_fused", {1, t, t, o.w, 1, o.f, o.f, true}, false, o.seconds, o.only, out);
    benchFused(ctx, "tile.conv2_fused", {1, t - 2, t - 2, o.w, o.f, o.f, o.f, true}, false, o.seconds, o.only, out);
  }
  nlohmann::json j;
  j["benchmark"] = "conv4d";
  j["device"] = deviceJson(choice.device);
  j["peak"] = peak.toJson();
  j["peak"]["device_fma_gflop_per_cpu_second"] = peakPerCpu;
  j["kernels"] = nlohmann::json::array();
  for (size_t i = 0; i < out.records.size(); ++i) {
    nlohmann::json k = out.records[i].toJson(peak);
    k["process_cpu_utilisation"] = out.utilisations[i];
    k["gflop_per_cpu_second"] = out.perCpu[i];
    k["fraction_of_fma_peak_per_cpu_second"] = out.perCpu[i] / peakPerCpu;
    j["kernels"].push_back(k);
  }
  std::cout << j.dump(2) << std::endl;
  return 0;
}

}  // namespace

CLPS_BENCH_COMMAND(conv4d, "conv4d",
                   "photometric and spatial convolutions of the 4D part (fwd, bwd data, bwd weights) at the model's "
                   "shapes, and the fully-convolutional tile forward",
                   [](CLI::App& sub) -> std::function<int()> {
                     auto o = std::make_shared<Options>();
                     cli::addDeviceOption(sub, o->device);
                     sub.add_option("--batch", o->batches, "batch sizes (default 64 256)");
                     sub.add_option("--w", o->w, "observation-map width")->check(CLI::PositiveNumber);
                     sub.add_option("--b", o->b, "spatial patch size")->check(CLI::Range(5, 64));
                     sub.add_option("--f", o->f, "channels")->check(CLI::PositiveNumber);
                     sub.add_option("--tile", o->tile, "spatial extent of the fully-convolutional tile (0: skip)")
                         ->check(CLI::Range(0, 1024));
                     sub.add_option("--seconds", o->seconds, "minimum time per measurement")->check(CLI::PositiveNumber);
                     sub.add_option("--only", o->only, "only the layers whose name contains this (e.g. n64.conv2_obs)");
                     sub.add_option("--peak-seconds", o->peakSeconds, "time per peak probe")->check(CLI::PositiveNumber);
                     sub.add_flag("!--no-backward", o->backward, "forward passes only");
                     return [o] { return run(*o); };
                   });

}  // namespace clps::bench
