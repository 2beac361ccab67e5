// clps-bench conv4d: the separable 4D convolution's kernels (photometric and spatial
// convolutions, forward and both backward passes, the fused forms of each pair and the combined
// form of the pair at one output position) at the model's
// shapes (clps/nn/layer_shapes.hpp; default w = 48, b = 5, f = 16) for each batch asked, and the
// forward passes of the fully-convolutional tile shape (N = 1, 34 x 34 spatial, w = 48) that inference runs.
// Each pass is first checked against its op's reference (the record's "reference_check"): at
// batch 1 for the batched records; for the tile, the forward at the tile shape on its first output
// row (the reference on the input's first rows, whose output is a prefix of the full one). JSON on
// stdout with the FMA peak of the same run.

#include <iostream>
#include <memory>
#include <sstream>

#include "clps/cli/app.hpp"
#include "clps/nn/conv4d_fused.hpp"
#include "clps/nn/layer_shapes.hpp"
#include "clps/nn/model_config.hpp"
#include "clps/nn/photometric_conv.hpp"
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

cl::Buffer upload(cl::Context& ctx, const std::vector<float>& host) {
  cl::Buffer buf(ctx, host.size() * sizeof(float));
  buf.write(host);
  return buf;
}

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
// process got while it was timed, its FLOP per CPU-second and its reference check.
struct Records {
  std::vector<KernelRecord> records;
  std::vector<double> utilisations;  // per record: CPU cores this process used while timed
  std::vector<double> perCpu;        // per record: GFLOP per CPU-second of this process
  std::vector<nlohmann::json> checks;
};

PassReferences<nn::PhotometricConvShape> referencesOf(const nn::PhotometricConv&) {
  return {nn::ref::photometricConvForward, nn::ref::photometricConvBackwardData,
          nn::ref::photometricConvBackwardWeights};
}
PassReferences<nn::SpatialConvShape> referencesOf(const nn::SpatialConv&) {
  return {nn::ref::spatialConvForward, nn::ref::spatialConvBackwardData, nn::ref::spatialConvBackwardWeights};
}

// The input rows that give one output row: a photometric convolution keeps the spatial rows, a
// spatial one (and a fused pair) is a 3 x 3 'valid' convolution over them.
int rowsForOneOutputRow(const nn::PhotometricConvShape&) {
  return 1;
}
int rowsForOneOutputRow(const nn::SpatialConvShape&) {
  return 3;
}
int rowsForOneOutputRow(const nn::FusedConv4dShape&) {
  return 3;
}

// The tile's check: y, the forward at the tile shape `s` (batch 1) of the input x, on its first
// output row against `reference(cut, x's first rows)`, cut = s with those rows only. Batch 1 with
// the rows outermost, so the cut input and output are prefixes of x and y.
template <class Shape, class Reference>
nlohmann::json checkFirstRow(const std::string& name, const Shape& s, const std::vector<float>& x, const cl::Buffer& y,
                             Reference reference) {
  Shape cut = s;
  cut.bh = rowsForOneOutputRow(s);
  const size_t inputPrefix = x.size() / s.bh * cut.bh;
  const std::vector<double> ref = reference(cut, std::vector<double>(x.begin(), x.begin() + inputPrefix));
  nlohmann::json j =
      checkAgainstReference(name + " forward, first output row", y.read<float>(ref.size()), ref, nn::kForwardTol);
  j["n"] = 1;
  j["output_rows"] = 1;
  return j;
}

// Times `enqueue` (plus a finish) and appends its record with its reference check.
void measure(cl::Context& ctx, KernelRecord r, const std::function<void()>& enqueue, double seconds,
             const nlohmann::json& check, Records& out) {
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
  out.checks.push_back(check);
}

KernelRecord makeRecord(const std::string& name, const nlohmann::json& shape, double flop, double bytes) {
  KernelRecord r;
  r.name = name;
  r.shape = shape;
  r.flop = flop;
  r.bytes = bytes;
  return r;
}

// Checks, then times the passes of one layer (Layer: PhotometricConv or SpatialConv) and appends
// records. `tile`: the fully-convolutional tile, forward only, checked on its first output row.
template <typename Layer>
void benchLayer(cl::Context& ctx, const std::string& name, const typename Layer::Shape& s, bool backward, bool tile,
                double seconds, const std::string& only, Records& out) {
  if (name.find(only) == std::string::npos) return;
  Layer layer(ctx, s);
  const auto refs = referencesOf(layer);
  nlohmann::json checks;
  if (tile) {
    std::mt19937 rng(97);
    const std::vector<float> x = randomFloats(s.inputCount(), rng), w = randomFloats(s.weightCount(), rng, 0.5f);
    cl::Buffer bx = upload(ctx, x), bw = upload(ctx, w), y(ctx, s.outputCount() * sizeof(float));
    layer.forward(bx, bw, y);
    ctx.finish();
    const std::vector<double> wd(w.begin(), w.end());
    checks["forward"] = checkFirstRow(
        name, s, x, y, [&](const auto& cut, const std::vector<double>& xd) { return refs.forward(cut, xd, wd); });
  } else {
    checks = checkPasses(ctx, layer, refs, name);
  }
  cl::Buffer x = filled(ctx, s.inputCount(), 0.5f), w = filled(ctx, s.weightCount(), 0.1f);
  cl::Buffer y(ctx, s.outputCount() * sizeof(float));
  auto record = [&](const std::string& pass, const std::function<void()>& enqueue) {
    measure(ctx, makeRecord(name + "." + pass, shapeJson(s), s.flops(), s.bytes()), enqueue, seconds, checks[pass],
            out);
  };
  record("forward", [&] { layer.forward(x, w, y); });
  if (!backward || tile) return;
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
// The fused forward's check against ref::fusedConv4dForward at batch 1 (the tile: on its first
// output row) and, with `first`, the first pair's backward against its two weight-gradient
// references at batch 1.
nlohmann::json checkFused(cl::Context& ctx, const std::string& name, nn::FusedConv4d& fused,
                          nn::FirstConv4dBackward* first, bool tile) {
  nn::FusedConv4dShape s = fused.shape();
  if (!tile) s.n = 1;
  std::mt19937 rng(97);
  const auto x = randomFloats(s.photometric().inputCount(), rng);
  const auto wo = randomFloats(s.photometric().weightCount(), rng, 0.5f);
  const auto ws = randomFloats(s.spatial().weightCount(), rng, 0.5f);
  const std::vector<double> xd(x.begin(), x.end()), wod(wo.begin(), wo.end()), wsd(ws.begin(), ws.end());
  cl::Buffer bx = upload(ctx, x), bwo = upload(ctx, wo), bws = upload(ctx, ws);
  cl::Buffer y(ctx, s.spatial().outputCount() * sizeof(float));
  fused.forward(bx, bwo, bws, y, s.n);
  ctx.finish();
  nlohmann::json checks;
  if (tile) {
    checks["forward"] = checkFirstRow(name, s, x, y, [&](const auto& cut, const std::vector<double>& xc) {
      return nn::ref::fusedConv4dForward(cut, xc, wod, wsd);
    });
    return checks;
  }
  checks["forward"] = checkAgainstReference(name + " forward", y.readAll<float>(),
                                            nn::ref::fusedConv4dForward(s, xd, wod, wsd), nn::kForwardTol);
  checks["forward"]["n"] = 1;
  if (!first) return checks;
  const auto dy = randomFloats(s.spatial().outputCount(), rng);
  const std::vector<double> dyd(dy.begin(), dy.end());
  cl::Buffer bdy = upload(ctx, dy), dwo(ctx, wo.size() * sizeof(float)), dws(ctx, ws.size() * sizeof(float));
  first->backward(bx, bdy, bwo, bws, dwo, dws, 1);
  ctx.finish();
  nlohmann::json backward;
  backward["photometric_weights"] =
      checkAgainstReference(name + " backward_first (photometric weights)", dwo.readAll<float>(),
                            nn::ref::firstConv4dPhotometricWeightGradient(s, xd, dyd, wsd), nn::kBackwardTol);
  backward["spatial_weights"] =
      checkAgainstReference(name + " backward_first (spatial weights)", dws.readAll<float>(),
                            nn::ref::firstConv4dSpatialWeightGradient(s, xd, dyd, wod), nn::kBackwardTol);
  backward["n"] = 1;
  backward["passed"] = true;
  checks["backward_first"] = backward;
  return checks;
}

void benchFused(cl::Context& ctx, const std::string& name, const nn::FusedConv4dShape& s, bool backward, bool tile,
                double seconds, const std::string& only, Records& out) {
  if (name.find(only) == std::string::npos) return;
  nn::FusedConv4d fused(ctx, s);
  std::unique_ptr<nn::FirstConv4dBackward> first;
  if (backward && !tile && s.cin == 1) first = std::make_unique<nn::FirstConv4dBackward>(ctx, s);
  const nlohmann::json checks = checkFused(ctx, name, fused, first.get(), tile);
  cl::Buffer x = filled(ctx, s.photometric().inputCount(), 0.5f);
  cl::Buffer wo = filled(ctx, s.photometric().weightCount(), 0.1f), ws = filled(ctx, s.spatial().weightCount(), 0.1f);
  cl::Buffer y(ctx, s.spatial().outputCount() * sizeof(float));
  nlohmann::json forwardShape = shapeJson(s);
  forwardShape["nominal_flop"] = s.flops();  // the two ops'; the cin = 1 path does fewer
  measure(
      ctx, makeRecord(name + ".forward", forwardShape, fused.flops(), s.bytes()), [&] { fused.forward(x, wo, ws, y); },
      seconds, checks["forward"], out);
  if (!first) return;
  cl::Buffer dy = filled(ctx, s.spatial().outputCount(), 0.25f), dwo(ctx, s.photometric().weightCount() * sizeof(float));
  cl::Buffer dws(ctx, s.spatial().weightCount() * sizeof(float));
  nlohmann::json shape = shapeJson(s);
  shape["replaced_flop"] = first->replacedFlops();
  measure(
      ctx, makeRecord(name + ".backward_first", shape, first->flops(), first->bytes()),
      [&] { first->backward(x, dy, wo, ws, dwo, dws); }, seconds, checks["backward_first"], out);
}

// A pair at one output position as one 4D convolution (CombinedConv4d, training and per-patch
// inference): its forward and its backward (dx and both weight gradients), checked at batch 1
// against the two ops' references in sequence. FLOP are the multiply-adds each does; in the
// shape, "nominal_flop" holds the two ops' forward and "replaced_flop" their four backward passes.
void benchCombined(cl::Context& ctx, const std::string& name, const nn::FusedConv4dShape& s, bool backward,
                   double seconds, const std::string& only, Records& out) {
  if (name.find(only) == std::string::npos) return;
  nn::CombinedConv4d combined(ctx, s);
  nn::FusedConv4dShape one = s;
  one.n = 1;
  std::mt19937 rng(97);
  const auto x = randomFloats(one.photometric().inputCount(), rng);
  const auto wo = randomFloats(s.photometric().weightCount(), rng, 0.25f);
  const auto ws = randomFloats(s.spatial().weightCount(), rng, 0.25f);
  const auto dy = randomFloats(one.spatial().outputCount(), rng);
  const std::vector<double> xd(x.begin(), x.end()), wod(wo.begin(), wo.end()), wsd(ws.begin(), ws.end()),
      dyd(dy.begin(), dy.end());
  cl::Buffer bx = upload(ctx, x), bwo = upload(ctx, wo), bws = upload(ctx, ws), bdy = upload(ctx, dy);
  cl::Buffer y(ctx, dy.size() * sizeof(float)), dx(ctx, x.size() * sizeof(float));
  cl::Buffer dwo(ctx, wo.size() * sizeof(float)), dws(ctx, ws.size() * sizeof(float));
  combined.forward(bx, bwo, bws, y, 1);
  combined.backward(bx, bdy, bwo, bws, &dx, dwo, dws, 1);
  ctx.finish();
  nlohmann::json checks;
  checks["forward"] = checkAgainstReference(name + " forward", y.readAll<float>(),
                                            nn::ref::fusedConv4dForward(one, xd, wod, wsd), nn::kForwardTol);
  checks["forward"]["n"] = 1;
  const auto dz = nn::ref::spatialConvBackwardData(one.spatial(), dyd, wsd);
  nlohmann::json b;
  b["data"] =
      checkAgainstReference(name + " backward (dx)", dx.readAll<float>(),
                            nn::ref::photometricConvBackwardData(one.photometric(), dz, wod), nn::kBackwardTol);
  b["photometric_weights"] =
      checkAgainstReference(name + " backward (photometric weights)", dwo.readAll<float>(),
                            nn::ref::photometricConvBackwardWeights(one.photometric(), xd, dz), nn::kBackwardTol);
  b["spatial_weights"] =
      checkAgainstReference(name + " backward (spatial weights)", dws.readAll<float>(),
                            nn::ref::spatialConvBackwardWeights(
                                one.spatial(), nn::ref::photometricConvForward(one.photometric(), xd, wod), dyd),
                            nn::kBackwardTol);
  b["n"] = 1;
  b["passed"] = true;
  checks["backward"] = b;
  cl::Buffer bxs = filled(ctx, s.photometric().inputCount(), 0.5f);
  cl::Buffer bwos = filled(ctx, s.photometric().weightCount(), 0.1f),
             bwss = filled(ctx, s.spatial().weightCount(), 0.1f);
  cl::Buffer ys(ctx, s.spatial().outputCount() * sizeof(float));
  nlohmann::json forwardShape = shapeJson(s);
  forwardShape["op"] = "conv4d_combined";
  forwardShape["nominal_flop"] = s.flops();
  measure(
      ctx, makeRecord(name + ".forward", forwardShape, combined.flops(), s.bytes()),
      [&] { combined.forward(bxs, bwos, bwss, ys); }, seconds, checks["forward"], out);
  if (!backward) return;
  ys = cl::Buffer();
  cl::Buffer dys = filled(ctx, s.spatial().outputCount(), 0.25f),
             dxs(ctx, s.photometric().inputCount() * sizeof(float));
  nlohmann::json shape = forwardShape;
  shape["replaced_flop"] = 2 * s.spatial().flops() + 2 * s.photometric().flops();
  measure(
      ctx, makeRecord(name + ".backward", shape, 2 * combined.flops(), s.bytes()),
      [&] { combined.backward(bxs, dys, bwos, bwss, &dxs, dwo, dws); }, seconds, checks["backward"], out);
}

int run(const Options& o) {
  auto choice = cl::selectDevice(o.device);
  std::cerr << "device: [" << choice.device.index << "] " << choice.device.label() << " (" << choice.reason << ")\n";
  cl::Context ctx(choice.device);
  const Peak peak = measurePeak(ctx, o.peakSeconds);
  const double peakPerCpu = fmaPeakPerCpuSecond(ctx, o.peakSeconds) * 1e-9;  // GFLOP per CPU-second
  std::cerr << "FMA peak: " << peak.deviceFmaGflops << " GFLOP/s, " << peakPerCpu << " GFLOP per CPU-second\n";
  nn::ModelConfig config;
  config.w = o.w;
  config.b = o.b;
  config.f = o.f;
  config.validate();
  // The separable 4D pairs of the model, in order: (conv{k}_obs, conv{k}_spatial).
  std::vector<std::pair<nn::LayerSpec, nn::LayerSpec>> pairs;
  const auto layers = config.layers();
  for (size_t i = 0; i + 1 < layers.size(); ++i)
    if (layers[i].kind == nn::LayerKind::PhotometricConv) pairs.emplace_back(layers[i], layers[i + 1]);
  // Batched records at each batch, then (forward only) the fully-convolutional tile of side o.tile.
  Records out;
  auto benchPairs = [&](const std::string& tag, int n, int side, bool tile) {
    for (int k = 0, s = side; k < static_cast<int>(pairs.size()); ++k, s -= 2) {
      const auto& [photometric, spatial] = pairs[k];
      const int layerSide = tile ? s : 0;  // 0: the layer's own (a patch)
      benchLayer<nn::PhotometricConv>(ctx, tag + photometric.name, nn::photometricConvShape(photometric, n, layerSide),
                                      o.backward, tile, o.seconds, o.only, out);
      benchLayer<nn::SpatialConv>(ctx, tag + spatial.name, nn::spatialConvShape(spatial, n, layerSide), o.backward,
                                  tile, o.seconds, o.only, out);
    }
    for (int k = 0, s = side; k < static_cast<int>(pairs.size()); ++k, s -= 2) {
      const auto& [photometric, spatial] = pairs[k];
      benchFused(ctx, tag + "conv" + std::to_string(k + 1) + "_fused",
                 nn::fusedConv4dShape(photometric, spatial, n, tile ? s : 0), o.backward, tile, o.seconds, o.only, out);
      if (!tile && s == 3 && photometric.cin > 1)  // the pair the network runs combined
        benchCombined(ctx, tag + "conv" + std::to_string(k + 1) + "_combined",
                      nn::fusedConv4dShape(photometric, spatial, n, 0), o.backward, o.seconds, o.only, out);
    }
  };
  for (int n : o.batches) benchPairs("n" + std::to_string(n) + ".", n, config.b, false);
  if (o.tile >= config.b) benchPairs("tile.", 1, o.tile, true);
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
    k["reference_check"] = out.checks[i];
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
