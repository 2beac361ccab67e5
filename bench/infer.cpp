// clps-bench infer: pixels/s of normal estimation with the network over a whole object (a
// DiLiGenT-layout folder), fully-convolutional (after a warm-up) and per-patch, at the given
// K_test values, with the process's peak memory, the FMA peak measured in the same run and the
// fraction of it reached (FLOP: ModelConfig::macsPerPixelFullyConvolutional per pixel and
// rotation); --profile adds a second, profiled run per K_test with the time of each stage and of
// each U-Net layer. The weights are Glorot-initialised: speed does not depend on them.
#include <sys/resource.h>

#include <algorithm>
#include <iostream>
#include <memory>

#include "clps/cli/app.hpp"
#include "clps/infer/unet4d_estimator.hpp"
#include "clps/ps/dataset_io.hpp"
#include "harness.hpp"

namespace clps::bench {
namespace {

struct InferOptions {
  std::string device, folder = CLPS_SOURCE_DIR "/../shared/data/diligent/ballPNG";
  std::vector<int> rotations{1, 12};
  int tile = 24;
  bool perPatch = true;
  bool profile = false;
  int perPatchPixels = 2048;  // per-patch runs on a subset of the mask (it is slow): the rate is what counts
  std::vector<std::string> conv{"auto"};
  nn::ModelConfig config;
};

double peakRssMiB() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return u.ru_maxrss / 1024.0;
}

int runInfer(const InferOptions& o) {
  auto choice = cl::selectDevice(o.device);
  std::cerr << "device: [" << choice.device.index << "] " << choice.device.label() << " (" << choice.reason << ")\n";
  const auto t0 = std::chrono::steady_clock::now();
  const ps::PhotometricData data = ps::loadFolder(o.folder);
  const double loadSeconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  nn::ModelFile model;
  model.config = o.config;
  model.weights = nn::glorotUniformInit(o.config, 1);
  const size_t pixels = data.maskedPixels();

  const Peak peak = [&] {
    cl::Context probe(choice.device);
    return measurePeak(probe, 0.5);
  }();
  const double flopPerPixelRotation = 2 * o.config.macsPerPixelFullyConvolutional();
  auto stagesJson = [](const std::vector<nn::StepTimer::StepTime>& times, double total) {
    nlohmann::json list = nlohmann::json::array();
    for (const auto& t : times)
      list.push_back({{"stage", t.name}, {"seconds", t.seconds}, {"fraction", t.seconds / total}});
    return list;
  };
  nlohmann::json runs = nlohmann::json::array();
  double warmupSeconds = 0;
  // One context per --conv algorithm, one after the other; the per-patch rate with the last.
  std::unique_ptr<cl::Context> ctxHolder;
  for (const std::string& conv : o.conv) {
  ctxHolder = std::make_unique<cl::Context>(choice.device, benchConvOverrides(conv));
  cl::Context& ctx = *ctxHolder;
  // Warm-up on the masked pixels of an 8 x 8 box at the first one (one to four tiles): the context
  // then holds every program the timed runs use, so their rates exclude the one-off builds.
  {
    ps::PhotometricData first = data;
    const size_t start = static_cast<size_t>(
        std::find_if(first.mask.begin(), first.mask.end(), [](uint8_t m) { return m != 0; }) - first.mask.begin());
    const size_t r0 = start / data.width, c0 = start % data.width;
    for (size_t i = 0; i < first.mask.size(); ++i) {
      const size_t r = i / data.width, c = i % data.width;
      if (r < r0 || r >= r0 + 8 || c < c0 || c >= c0 + 8) first.mask[i] = 0;
    }
    infer::UNet4dOptions fc;
    fc.tile = o.tile;
    infer::EstimateTiming t;
    infer::UNet4dEstimator(ctx, model, fc).estimate(first, {}, &t);
    warmupSeconds += t.seconds;
  }
  for (int k : o.rotations) {
    infer::UNet4dOptions fc;
    fc.rotations = k;
    fc.tile = o.tile;
    infer::EstimateTiming t;
    const double cpu0 = processCpuSeconds();
    infer::UNet4dEstimator(ctx, model, fc).estimate(data, {}, &t);
    const double cpuSeconds = processCpuSeconds() - cpu0;  // the least disturbed by the neighbours
    const double gflops = flopPerPixelRotation * pixels * k / t.seconds * 1e-9;
    nlohmann::json run{{"path", "fully_convolutional"},
                       {"conv", conv},
                       {"k_test", k},
                       {"seconds", t.seconds},
                       {"rotation_seconds", t.rotationSeconds},
                       {"pixels", pixels},
                       {"pixels_per_s", pixels / t.seconds},
                       {"cpu_seconds", cpuSeconds},
                       {"pixels_per_cpu_s", pixels / cpuSeconds},
                       {"network_pixels_evaluated", t.networkPixels},
                       {"front_pixels_evaluated", t.frontPixels},
                       {"flop_per_pixel_rotation", flopPerPixelRotation},
                       {"gflops", gflops},
                       {"fraction_of_fma_peak", gflops / peak.deviceFmaGflops},
                       {"peak_rss_mib_so_far", peakRssMiB()}};
    std::cerr << "fully-convolutional K=" << k << " --conv " << conv << ": " << t.seconds << " s\n";
    if (o.profile) {  // a second run: profiling waits between stages, so it is timed apart
      fc.profileStages = true;
      infer::EstimateTiming p;
      infer::UNet4dEstimator(ctx, model, fc).estimate(data, {}, &p);
      run["profiled_seconds"] = p.seconds;
      run["stages"] = stagesJson(p.stages, p.seconds);
      run["unet_layers"] = stagesJson(p.unetLayers, p.seconds);
    }
    runs.push_back(run);
  }
  }
  cl::Context& ctx = *ctxHolder;
  if (o.perPatch) {
    // A subset of the mask (every n-th masked pixel) keeps this affordable; rate = pixels / time.
    ps::PhotometricData subset = data;
    const size_t stride = std::max<size_t>(1, pixels / o.perPatchPixels);
    size_t seen = 0, kept = 0;
    for (auto& m : subset.mask)
      if (m) m = (seen++ % stride == 0) ? (++kept, 1) : 0;
    infer::UNet4dOptions pp;
    pp.rotations = 1;
    pp.perPatch = true;
    infer::EstimateTiming t;
    infer::UNet4dEstimator(ctx, model, pp).estimate(subset, {}, &t);
    runs.push_back({{"path", "per_patch"},
                    {"k_test", 1},
                    {"seconds", t.seconds},
                    {"pixels", kept},
                    {"pixels_per_s", kept / t.seconds},
                    {"peak_rss_mib_so_far", peakRssMiB()}});
  }
  nlohmann::json j{{"benchmark", "infer"},
                   {"device", deviceJson(choice.device)},
                   {"peak", peak.toJson()},
                   {"object", o.folder},
                   {"masked_pixels", pixels},
                   {"warmup_seconds", warmupSeconds},
                   {"lights", data.numLights()},
                   {"load_seconds", loadSeconds},
                   {"config", o.config.toJson()},
                   {"tile", o.tile},
                   {"flop_counting", "the direct algorithm's multiply-adds: with Winograd the fraction of the "
                                     "FMA peak may exceed 1"},
                   {"runs", runs},
                   {"peak_rss_mib", peakRssMiB()}};
  std::cout << j.dump(2) << std::endl;
  return 0;
}

}  // namespace

CLPS_BENCH_COMMAND(infer, "infer", "pixels/s of network inference over a whole object, and peak memory",
                   [](CLI::App& sub) -> std::function<int()> {
                     auto o = std::make_shared<InferOptions>();
                     cli::addDeviceOption(sub, o->device);
                     sub.add_option("--object", o->folder, "DiLiGenT-layout folder")->check(CLI::ExistingDirectory);
                     sub.add_option("--k-test", o->rotations, "rotation counts to time");
                     sub.add_option("--tile", o->tile, "fully-convolutional tile side");
                     sub.add_option("--per-patch-pixels", o->perPatchPixels, "pixels for the per-patch rate");
                     sub.add_flag("!--no-per-patch", o->perPatch, "skip the per-patch measurement");
                     sub.add_flag("--profile", o->profile,
                                  "add a profiled run per K_test: seconds per stage and per U-Net layer");
                     sub.add_option("--w", o->config.w, "observation-map size");
                     sub.add_option("--conv", o->conv,
                                    "3x3 convolution algorithms to time in turn: direct, winograd, auto, each optionally with "
                                    "kernel parameters after commas (auto,winograd.backward_weights_tile=4)")
                         ->check(benchConvValidator());
                     return [o] { return runInfer(*o); };
                   });

}  // namespace clps::bench
