// clps-bench ps: for one full DiLiGenT object, the load time (decoding every image, grey values,
// mask, ground truth), the least-squares solve, and the observation-map construction rate in
// pixels x lights per second (one map = one pixel's lights): on the device for b x b patches
// (the network's samples, unrotated and rotated) and dense tiles, and for the host reference.
// Bandwidth is the map bytes written (the dominant traffic) against the triad bandwidth measured
// in the same run.
#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <iostream>

#include "clps/cli/app.hpp"
#include "clps/ps/classical.hpp"
#include "clps/ps/dataset_io.hpp"
#include "clps/ps/device_observation_map.hpp"
#include "harness.hpp"

namespace clps::bench {
namespace {

namespace fs = std::filesystem;

fs::path defaultObject() {
  const char* env = std::getenv("CLPS_DILIGENT_DIR");
  const fs::path root = env && *env ? fs::path(env) : fs::path(CLPS_SOURCE_DIR) / ".." / "shared" / "data" / "diligent";
  return root / "ballPNG";
}

struct Options {
  std::string device, object;
  int batch = 256, tile = 80, w = 48, b = 5;  // 80 x 80 maps = 256 x 5 x 5: equal output sizes
  double seconds = 0.5;
};

int runPs(const Options& o) {
  const fs::path object = o.object.empty() ? defaultObject() : fs::path(o.object);
  auto choice = chooseDevice(o.device);
  cl::Context ctx(choice.device);
  const Peak peak = measurePeak(ctx, 0.3);

  ps::LoadOptions load;
  load.progress = false;
  ps::PhotometricData data;
  const Timing loadT = timeIt([&] { data = ps::loadFolder(object, load); }, 2, 0.0, 3);
  const Timing lstsqT = timeIt([&] { (void)ps::solveLeastSquares(data); }, 3, o.seconds);
  const auto pixels = ps::maskedPixelList(data);
  const int L = data.numLights();
  const ps::MapGeometry g{o.w, o.b};
  std::cerr << data.name << ": " << data.width << " x " << data.height << ", " << L << " lights, " << pixels.size()
            << " masked pixels\n";

  nlohmann::json j;
  j["benchmark"] = "ps";
  j["device"] = deviceJson(choice.device);
  j["peak"] = peak.toJson();
  j["object"] = {{"path", object.string()}, {"width", data.width}, {"height", data.height}, {"lights", L},
                 {"masked_pixels", pixels.size()}};
  j["load_s"] = {{"min", loadT.min}, {"median", loadT.median}, {"reps", loadT.reps}};
  j["lstsq_s"] = {{"min", lstsqT.min}, {"median", lstsqT.median}, {"reps", lstsqT.reps}};

  ps::DeviceObservationMaps dev(ctx, data, g);
  j["kernels"] = nlohmann::json::array();
  auto record = [&](const std::string& name, size_t maps, const Timing& t, double flopPerMap) {
    KernelRecord k;
    k.name = name;
    k.shape = {{"maps", maps}, {"w", g.w}, {"b", g.b}, {"lights", L}};
    k.flop = flopPerMap * maps;
    k.bytes = static_cast<double>(maps) * g.mapFloats() * sizeof(float);
    k.timing = t;
    nlohmann::json r = k.toJson(peak);
    r["pixel_lights_per_s"] = static_cast<double>(maps) * L / t.median;
    r["fraction_of_triad_bandwidth"] = peak.deviceTriadGBs > 0 ? r["gbs"].get<double>() / peak.deviceTriadGBs : 0.0;
    j["kernels"].push_back(r);
    std::cerr << name << ": " << r["pixel_lights_per_s"].get<double>() / 1e6 << " M pixel-lights/s, " << r["gbs"].get<double>()
              << " GB/s written\n";
  };

  // Patches: every masked pixel once, in batches (the network's input pipeline).
  const size_t batch = std::min<size_t>(o.batch, pixels.size());
  cl::Buffer out(ctx, batch * g.patchFloats() * sizeof(float));
  for (const double deg : {0.0, 30.0}) {
    const ps::ViewRotation r = ps::ViewRotation::ofDegrees(deg);
    dev.setLights(r);
    // Time one batch repeatedly (the centres' upload is part of each call, as in use).
    const std::vector<std::array<int, 2>> centres(pixels.begin(), pixels.begin() + batch);
    const Timing t = timeIt([&] { dev.patches(centres, r, out).wait(); }, 3, o.seconds);
    record(deg == 0 ? "obs_patches" : "obs_patches_rotated_30deg", batch * g.b * g.b, t, deg == 0 ? 0.0 : 32.0 * L);
  }
  // Dense tile over the mask's neighbourhood (the fully-convolutional input of inference).
  {
    dev.setLights({});
    const int th = std::min(o.tile, data.height), tw = std::min(o.tile, data.width);
    const auto& p0 = pixels[pixels.size() / 2];
    const int y0 = std::max(0, p0[0] - th / 2), x0 = std::max(0, p0[1] - tw / 2);
    cl::Buffer tileOut(ctx, static_cast<size_t>(th) * tw * g.mapFloats() * sizeof(float));
    const Timing t = timeIt([&] { dev.tile(y0, x0, th, tw, 0, 0, {}, tileOut).wait(); }, 3, o.seconds);
    record("obs_tile", static_cast<size_t>(th) * tw, t, 0.0);
  }
  // Host reference: the scalar code the tests compare against, single-threaded, writing the same
  // number of patches into an output as large as the device's (not a cache-resident buffer).
  {
    std::vector<float> host(batch * g.patchFloats());
    const Timing t = timeIt([&] {
      for (size_t i = 0; i < batch; ++i) ps::buildPatch(data, pixels[i][0], pixels[i][1], g, {}, host.data() + i * g.patchFloats());
    }, 2, o.seconds);
    const double rate = static_cast<double>(batch) * g.b * g.b * L / t.median;
    j["host_reference"] = {{"name", "buildPatch (1 thread)"}, {"maps", batch * g.b * g.b}, {"time_ms_median", t.median * 1e3},
                           {"pixel_lights_per_s", rate}};
    std::cerr << "host reference: " << rate / 1e6 << " M pixel-lights/s\n";
  }
  return printResult(j);
}

void addOptions(CLI::App& sub, Options& o) {
  cli::addDeviceOption(sub, o.device);
  sub.add_option("--object", o.object, "object folder (default: $CLPS_DILIGENT_DIR/ballPNG)");
  sub.add_option("--batch", o.batch, "patches per kernel call")->check(CLI::PositiveNumber);
  sub.add_option("--tile", o.tile, "dense tile side")->check(CLI::PositiveNumber);
  sub.add_option("--seconds", o.seconds, "minimum time per measurement")->check(CLI::PositiveNumber);
}

}  // namespace

CLPS_BENCH_COMMAND(
    ps,
    commandOf<Options>("ps",
                       "DiLiGenT object: load time, least squares, observation-map construction rate (device and host)",
                       addOptions, runPs));

}  // namespace clps::bench
