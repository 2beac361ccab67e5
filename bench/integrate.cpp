// clps-bench integrate: normal integration of a full DiLiGenT-size object (its ground-truth
// normals over its mask: catPNG, 45,200 pixels, by default) by both methods, and the depth
// difference between them. Falls back to the renderer's turtle at 420 x 420 (about 46,000
// pixels) when the DiLiGenT object is not there.
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <thread>

#include "clps/ps/dataset_io.hpp"
#include "clps/ps/integration.hpp"
#include "clps/render/geometry.hpp"
#include "harness.hpp"

namespace clps::bench {
namespace {

namespace fs = std::filesystem;

struct Options {
  std::string object;
  double seconds = 1;
};

int runIntegrate(const Options& o) {
  const char* env = std::getenv("CLPS_DILIGENT_DIR");
  const fs::path root = env && *env ? fs::path(env) : fs::path(CLPS_SOURCE_DIR) / ".." / "shared" / "data" / "diligent";
  const fs::path object = o.object.empty() ? root / "catPNG" : fs::path(o.object);
  std::vector<float> normals;
  std::vector<uint8_t> mask;
  int w = 0, h = 0;
  std::string source;
  if (fs::exists(object / "Normal_gt.mat") && fs::exists(object / "mask.png")) {
    const ps::FloatImage m = ps::readImage(object / "mask.png");
    w = m.width, h = m.height;
    mask = ps::readMask(object / "mask.png", w, h);
    normals = ps::readNormalsMat(object / "Normal_gt.mat", w, h);
    source = object.string() + " (ground-truth normals)";
  } else {
    if (!o.object.empty()) throw Error(o.object + ": no Normal_gt.mat and mask.png");
    const render::SurfaceGrid g = render::rasterise(render::suiteShape(render::SuiteShape::Turtle, 420), 420, 420, 0, false);
    w = h = 420, mask = g.mask;
    for (const auto& n : g.normal) normals.insert(normals.end(), {n.x, n.y, n.z});
    source = "rendered turtle 420 x 420 (" + object.string() + " not found)";
  }
  nlohmann::json j;
  j["benchmark"] = "integrate";
  size_t pixels = 0;
  for (auto m : mask) pixels += m != 0;
  j["object"] = {{"source", source}, {"width", w}, {"height", h}, {"pixels", pixels}};
  j["host_threads"] = std::thread::hardware_concurrency();
  std::vector<float> z[2];
  for (const auto method : {ps::IntegrationMethod::Poisson, ps::IntegrationMethod::Bilateral}) {
    ps::IntegrationOptions opt;
    opt.method = method;
    ps::Surface s;
    const Timing t = timeIt([&] { s = ps::integrateNormals(normals, mask, w, h, opt); }, 2, o.seconds, 20);
    z[method == ps::IntegrationMethod::Bilateral] = s.z;
    const std::string name = ps::integrationMethodName(method);
    j[name] = {{"min_s", t.min}, {"median_s", t.median}, {"reps", t.reps}, {"solves", s.iterations},
               {"components", s.components}};
    std::cerr << name << ": " << t.median << " s median over " << t.reps << " runs, " << s.iterations << " solves\n";
  }
  double se = 0;
  size_t n = 0;
  for (size_t p = 0; p < z[0].size(); ++p)
    if (!std::isnan(z[0][p])) se += std::pow(z[0][p] - z[1][p], 2), ++n;
  j["rms_difference_px"] = std::sqrt(se / n);  // both have zero mean per component
  return printResult(j);
}

void addOptions(CLI::App& sub, Options& o) {
  sub.add_option("--object", o.object, "object folder with Normal_gt.mat and mask.png (default: catPNG)");
  sub.add_option("--seconds", o.seconds, "minimum time per measurement")->check(CLI::PositiveNumber);
}

}  // namespace

CLPS_BENCH_COMMAND(
    integrate,
    commandOf<Options>(
        "integrate",
        "normal integration time of a DiLiGenT-size object (catPNG's ground truth), Poisson and bilateral (JSON)",
        addOptions, runIntegrate));

}  // namespace clps::bench
