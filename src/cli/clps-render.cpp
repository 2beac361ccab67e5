// clps-render: synthetic photometric stereo scenes on disk (docs/samples.md).
//   clps-render scene OUT          one scene in the DiLiGenT layout (or CyclesPS with --layout)
//   clps-render suite OUT          the fixed synthetic test suite (+ least-squares errors with --evaluate)
//   clps-render from-cyclesps OBJECT SET OUT   a CyclesPS object rewritten in the DiLiGenT layout
//   clps-render contact-sheet OUT.png           random training scenes tiled into one image
//   clps-render capture OUT        an own capture: object, mirror and matte spheres, no light files (docs/capture.md)
//   clps-render mesh-scene OUT --meshes DIR   a path-traced mesh scene of the training recipe, DiLiGenT layout
#include <cmath>
#include <filesystem>
#include <iomanip>
#include <iostream>
#include <nlohmann/json.hpp>

#include "clps/cli/app.hpp"
#include "clps/ps/classical.hpp"
#include "clps/ps/dataset_io.hpp"
#include "clps/ps/evaluation.hpp"
#include "clps/render/capture.hpp"
#include "clps/render/lights.hpp"
#include "clps/render/mesh_samples.hpp"
#include "clps/render/scene_io.hpp"
#include "clps/util/atomic_file.hpp"
#include "clps/util/paths.hpp"
#include "clps/util/progress.hpp"

namespace fs = std::filesystem;
using namespace clps::render;

namespace {

// The scene's own options (clps::render::SceneOptions) and where it goes.
struct SceneCommand : clps::render::SceneOptions {
  std::string out, layout = "diligent", set = "specular";
};
constexpr int kMaxSize = kMaxSceneSize;

int runScene(const SceneCommand& o) {
  const RenderedScene r = renderScene(sceneRequest(o));
  if (o.layout == "diligent") {
    clps::ps::writeDiligentFolder(o.out, r.scene);
  } else if (o.layout == "cyclesps") {
    writeCyclesPsObject(o.out, o.set, r.scene);
  } else {
    throw clps::Error("unknown --layout '" + o.layout + "' (expected diligent or cyclesps)");
  }
  size_t pixels = 0;
  for (auto m : r.scene.mask) pixels += m;
  std::cout << "wrote " << o.out << ": " << r.scene.directions.size() / 3 << " lights, " << o.size << " x " << o.size
            << ", " << pixels << " object pixels, exposure " << r.exposure << "\n";
  return 0;
}

struct SuiteOptions {
  std::string out, diligentLights;
  int size = 256, threads = 0;
  bool evaluate = false;
};

// A random mesh scene of the training recipe (MeshSceneSampling's defaults at the image's size)
// rendered noise-free under `lights` (the scene options' light choices), for looking at and
// evaluating on.
struct MeshSceneCommand {
  std::string out, lightFile;
  std::vector<std::string> meshes;
  uint64_t seed = 1;
  int size = 256, lights = 96, paths = 16, bounces = 2, threads = 0;
  double cap = 0;
};

int runMeshScene(const MeshSceneCommand& o) {
  if (clps::paths::exists(o.out)) throw clps::Error(o.out + ": already exists");
  const MeshLibrary library = MeshLibrary::load(std::vector<fs::path>(o.meshes.begin(), o.meshes.end()));
  MeshSceneSampling sampling;
  sampling.gridSize = o.size;
  // The recipe's cell sizes are for 64-pixel scenes: scaled with the image, so that a larger
  // rendering shows the same scene at a finer resolution.
  sampling.minCellPixels *= o.size / 64.0, sampling.maxCellPixels *= o.size / 64.0;
  Rng rng(hashSeed(o.seed, 0x3e5ce));
  SceneRequest q;
  q.width = q.height = o.size;
  q.seed = o.seed;
  q.threads = o.threads;
  q.mesh = std::make_shared<const MeshScene>(sampleMeshScene(rng, library, sampling));
  q.tracing.bounces = o.bounces, q.tracing.pathsPerPixel = o.paths;
  if (!o.lightFile.empty()) {
    q.lights = readLightDirections(o.lightFile);
  } else if (o.cap > 0) {
    q.lights = uniformCap(o.lights, o.cap, rng.uniform(0, 2 * M_PI));
  } else {
    Rng lightRng(hashSeed(o.seed, 0x11648));
    q.lights = uniformHemisphere(o.lights, lightRng.uniform(0, 2 * M_PI), 0, lightRng);
  }
  const RenderedScene r = renderScene(q);
  clps::ps::writeDiligentFolder(o.out, r.scene);
  size_t pixels = 0;
  for (auto m : r.scene.mask) pixels += m;
  std::cout << "wrote " << o.out << ": " << q.mesh->surfaces.size() << " surfaces, " << q.lights.size() << " lights, "
            << o.size << " x " << o.size << ", " << pixels << " object pixels, exposure " << r.exposure << "\n";
  return 0;
}

int runSuite(const SuiteOptions& o) {
  if (clps::paths::exists(fs::path(o.out) / "suite.json")) throw clps::Error(o.out + ": a suite is already there (suite.json)");
  std::vector<Vec3> diligent;
  if (!o.diligentLights.empty()) diligent = readLightDirections(o.diligentLights);
  clps::paths::createFolders(o.out);
  nlohmann::json listing = nlohmann::json::array(), errors = nlohmann::json::array();
  const auto entries = suiteEntries();
  clps::Progress progress("suite", entries.size());
  for (const auto& e : entries) {
    SceneRequest q = suiteRequest(e, o.size, diligent);
    q.threads = o.threads;
    const fs::path folder = fs::path(o.out) / e.name;
    const RenderedScene r = renderScene(q);
    if (!clps::paths::exists(folder)) clps::ps::writeDiligentFolder(folder, r.scene);
    listing.push_back({{"name", e.name}, {"shape", e.name.substr(0, e.name.find('_'))}, {"material", familyName(e.family)},
                       {"lights", e.lightSet}, {"exposure", r.exposure}});
    if (o.evaluate) {
      const auto data = toPhotometricData(r.scene, e.name);
      const auto normals = clps::ps::solveLeastSquares(data);
      const auto stats = clps::ps::errorStats(clps::ps::angularErrorMap(normals, data.normals, data.mask));
      nlohmann::json j = clps::ps::toJson(stats);
      j["name"] = e.name;
      errors.push_back(j);
      std::cerr << "\n" << clps::ps::humanLine(e.name, stats) << "\n";
    }
    progress.advance();
  }
  progress.finish();
  clps::writeFileAtomically(fs::path(o.out) / "suite.json",
                            nlohmann::json{{"size", o.size}, {"scenes", listing}}.dump(2) + "\n");
  if (o.evaluate) {
    clps::writeFileAtomically(fs::path(o.out) / "lstsq.json", errors.dump(2) + "\n");
    std::cout << std::left << std::setw(28) << "scene" << "lstsq mean (deg)\n";
    for (const auto& j : errors)
      std::cout << std::setw(28) << j["name"].get<std::string>() << std::fixed << std::setprecision(2)
                << j["mean_deg"].get<double>() << "\n";
  }
  std::cout << "wrote " << entries.size() << " scenes to " << o.out << "\n";
  return 0;
}

int runFromCyclesPs(const std::string& object, const std::string& set, const std::string& out) {
  const auto d = readCyclesPsObject(object, set);
  clps::ps::SceneToWrite s;
  s.width = d.width, s.height = d.height;
  const size_t n = static_cast<size_t>(d.numLights()), plane = d.pixels();
  s.directions = d.lights;
  s.intensities.assign(3 * n, 1.0f);
  s.images.resize(n * plane * 3);
  for (size_t j = 0; j < n; ++j)
    for (size_t p = 0; p < plane; ++p)
      for (int c = 0; c < 3; ++c) s.images[(j * plane + p) * 3 + c] = d.images[j * plane + p];
  s.mask = d.mask;
  s.normals = d.normals;
  clps::ps::writeDiligentFolder(out, s);
  std::cout << "wrote " << out << ": " << n << " lights (grey), " << d.width << " x " << d.height << "\n";
  return 0;
}

int runContactSheet(const std::string& out, uint64_t seed, int columns, int rows, int tile) {
  // Each tile: one random training scene (the pipeline's generator, at `tile` pixels) under one
  // light 30..60 degrees from the view axis, with the pipeline's sensor; the last row shows the
  // test-suite shapes.
  const int w = columns * tile, h = rows * tile;
  std::vector<float> sheet(static_cast<size_t>(w) * h * 3, 0.0f);
  for (int t = 0; t < columns * rows; ++t) {
    Rng rng(hashSeed(seed, 0xc0ac7, t));
    SceneRequest q;
    q.width = q.height = tile;
    SceneSampling sampling;
    sampling.colour = t % 5 == 4;
    const int row = t / columns;
    if (row == rows - 1) {
      const SuiteEntry e = suiteEntries()[static_cast<size_t>((t % columns) * 3 % suiteEntries().size())];
      q = suiteRequest(e, tile, {});
    } else {
      q.geometry = sampleScene(rng, tile, sampling);
      q.colour = sampling.colour;
      q.ambient = static_cast<float>(rng.uniform(0, 0.03));
      q.sensor.fullWell = rng.logUniform(2000, 50000);
      q.sensor.readNoise = rng.logUniform(1e-4, 3e-3);
    }
    const double angle = rng.uniform(30, 60) * M_PI / 180, az = rng.uniform(0, 2 * M_PI);
    q.lights = {Vec3{static_cast<float>(std::sin(angle) * std::cos(az)), static_cast<float>(std::sin(angle) * std::sin(az)),
                     static_cast<float>(std::cos(angle))}};
    q.exposureQuantile = 0.98, q.exposureLevel = 0.8;
    q.seed = hashSeed(seed, t);
    const RenderedScene r = renderScene(q);
    const int ox = (t % columns) * tile, oy = row * tile;
    for (int y = 0; y < tile; ++y)
      for (int x = 0; x < tile; ++x)
        for (int c = 0; c < 3; ++c)
          sheet[(static_cast<size_t>(oy + y) * w + ox + x) * 3 + c] =
              std::sqrt(r.scene.images[(static_cast<size_t>(y) * tile + x) * 3 + c]);  // gamma 2 for viewing
  }
  clps::ps::writePng8(out, sheet.data(), w, h, 3);
  std::cout << "wrote " << out << " (" << w << " x " << h << ", gamma 2 for display)\n";
  return 0;
}

struct CaptureOptions {
  SceneCommand scene;
  double focal = 0, sphereRadius = 0, lightRadius = 2.5;
};

int runCapture(CaptureOptions o) {
  if (!(o.scene.cap > 0) || o.scene.cap >= 90) throw clps::Error("--cap must be in (0, 90) degrees");
  CaptureRequest q;
  q.object = sceneRequest(o.scene);
  const int size = o.scene.size;
  for (CalibrationTarget* t : {&q.chrome, &q.matte}) {
    // Off the image centre by a fraction of a pixel, so that no symmetry helps the fits.
    t->col = 0.5 * (size - 1) + 0.37, t->row = 0.5 * (size - 1) - 0.21;
    t->radius = o.sphereRadius > 0 ? o.sphereRadius : 0.4 * size;
    t->camera.focal = o.focal;
  }
  q.chrome.kind = SphereTarget::Mirror, q.chrome.lightRadiusDeg = o.lightRadius;
  q.matte.kind = SphereTarget::Matte;
  writeRenderedCapture(o.scene.out, q);
  std::cout << "wrote " << o.scene.out << ": object/, chrome/, matte/ (" << q.object.lights.size() << " lights, " << size
            << " x " << size << "), truth/\n";
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"clps-render: synthetic photometric stereo scenes (DiLiGenT or CyclesPS layout)", "clps-render"};
  app.require_subcommand(1);
  std::function<int()> chosen;

  SceneCommand so;
  CLI::App* scene = app.add_subcommand("scene", "render one scene into a new folder");
  scene->add_option("out", so.out, "output folder (must not exist)")->required();
  scene->add_option("--seed", so.seed, "scene seed (geometry, materials, lights, noise)");
  scene->add_option("--size", so.size, "image side in pixels, 8 to 4096 (default 256)")->check(clps::cli::integerIn(8, kMaxSize));
  scene->add_option("--shape", so.shape, "random | sphere | turtle | bowl (default random)");
  scene->add_option("--material", so.material, "diffuse | specular | metallic | glossy | mixed | lambertian");
  scene->add_option("--lights", so.lights, "number of lights, uniform over the hemisphere (default 96)");
  scene->add_option("--cap", so.cap, "spread the lights uniformly within this angle of the view axis (degrees, (0, 90])")
      ->check(clps::cli::numberIn(0, 90, true));
  scene->add_option("--jitter", so.jitter, "random jitter of the uniform pattern (degrees)")->check(clps::cli::numberIn(0, 90));
  scene->add_option("--light-file", so.lightFile, "render under these directions (rows 'x y z', e.g. light_directions.txt)");
  scene->add_option("--min-intensity", so.minIntensity, "per-light intensities drawn in [min, max] (default 1)")
      ->check(clps::cli::positiveNumber());
  scene->add_option("--max-intensity", so.maxIntensity, "")->check(clps::cli::positiveNumber());
  scene->add_flag("--colour", so.colour, "RGB materials and light colours (default grey)");
  scene->add_flag("--no-shadows", so.noShadows, "no cast shadows (attached shadows remain)");
  scene->add_flag("--no-interreflections", so.noInterreflections, "no inter-reflections");
  scene->add_flag("--no-saturation", so.noSaturation, "expose so that nothing saturates");
  scene->add_option("--ambient", so.ambient, "ambient level, fraction of the mean light intensity")
      ->check(clps::cli::nonNegativeNumber());
  scene->add_option("--bits", so.bits, "quantisation: 8 or 16 (default 16)");
  scene->add_option("--full-well", so.fullWell, "shot noise: electrons at full scale (0: none)")->check(clps::cli::nonNegativeNumber());
  scene->add_option("--read-noise", so.readNoise, "read noise, fraction of full scale (0: none)")->check(clps::cli::nonNegativeNumber());
  scene->add_option("--calibration-error", so.calibration, "written light directions off by ~this (degrees, Gaussian)")
      ->check(clps::cli::nonNegativeNumber());
  scene->add_option("--intensity-error", so.calibrationIntensity, "written intensities off by ~this (relative, Gaussian)")
      ->check(clps::cli::nonNegativeNumber());
  scene->add_option("--layout", so.layout, "diligent | cyclesps (default diligent)");
  scene->add_option("--set", so.set, "CyclesPS image set name (images_<set>; default specular)");
  scene->add_option("--threads", so.threads, "render threads (default: all cores)")->check(clps::cli::integerIn(0, 1024));
  scene->callback([&] { chosen = [&] { return runScene(so); }; });

  SuiteOptions su;
  CLI::App* suite = app.add_subcommand("suite", "render the fixed synthetic test suite");
  suite->add_option("out", su.out, "output folder")->required();
  suite->add_option("--size", su.size, "image side in pixels, 8 to 4096 (default 256)")->check(clps::cli::integerIn(8, kMaxSize));
  suite->add_option("--diligent-lights", su.diligentLights,
                    "light_directions.txt for the DiLiGenT-pattern scenes (default: 96 spread within 43 degrees)");
  suite->add_flag("--evaluate", su.evaluate, "solve each scene by least squares and report the angular errors");
  suite->add_option("--threads", su.threads, "render threads (default: all cores)")->check(clps::cli::integerIn(0, 1024));
  suite->callback([&] { chosen = [&] { return runSuite(su); }; });

  std::string object, set, out;
  CLI::App* conv = app.add_subcommand("from-cyclesps", "rewrite a CyclesPS object (PRPS/<shape>) in the DiLiGenT layout");
  conv->add_option("object", object, "CyclesPS object folder (holds light.txt, gt_normal.tif, images_<set>/)")->required();
  conv->add_option("set", set, "image set: specular, metallic, diffuse or images_<name>")->required();
  conv->add_option("out", out, "output folder (must not exist)")->required();
  conv->callback([&] { chosen = [&] { return runFromCyclesPs(object, set, out); }; });

  std::string sheetOut;
  uint64_t sheetSeed = 1;
  int columns = 6, rows = 4, tile = 96;
  CLI::App* sheet = app.add_subcommand("contact-sheet", "tile random training scenes under one light into a PNG");
  sheet->add_option("out", sheetOut, "output PNG")->required();
  sheet->add_option("--seed", sheetSeed, "seed");
  sheet->add_option("--columns", columns, "tiles per row (default 6)")->check(clps::cli::integerIn(1, 64));
  sheet->add_option("--rows", rows, "rows (default 4; the last shows the test-suite shapes)")->check(clps::cli::integerIn(1, 64));
  sheet->add_option("--tile", tile, "tile side in pixels (default 96)")->check(clps::cli::integerIn(8, 1024));
  sheet->callback([&] { chosen = [&] { return runContactSheet(sheetOut, sheetSeed, columns, rows, tile); }; });

  CaptureOptions co;
  co.scene.shape = "turtle", co.scene.material = "diffuse", co.scene.lights = 24, co.scene.cap = 50;
  co.scene.minIntensity = 0.5, co.scene.maxIntensity = 1.5;
  CLI::App* cap = app.add_subcommand("capture", "render an own capture: object/, chrome/, matte/ images without light files, truth/");
  cap->add_option("out", co.scene.out, "output folder (must not exist)")->required();
  cap->add_option("--seed", co.scene.seed, "seed (materials, lights, intensities)");
  cap->add_option("--size", co.scene.size, "image side in pixels (default 256)")->check(clps::cli::integerIn(8, kMaxSize));
  cap->add_option("--shape", co.scene.shape, "sphere | turtle | bowl | random (default turtle)");
  cap->add_option("--material", co.scene.material, "the object's material family (default diffuse)");
  cap->add_option("--lights", co.scene.lights, "number of lights (default 24)");
  cap->add_option("--cap", co.scene.cap, "lights spread uniformly within this angle of the view axis (degrees, default 50)")
      ->check(clps::cli::numberIn(0, 90, true));
  cap->add_option("--min-intensity", co.scene.minIntensity, "per-light intensities drawn in [min, max] (default 0.5..1.5)")
      ->check(clps::cli::positiveNumber());
  cap->add_option("--max-intensity", co.scene.maxIntensity, "")->check(clps::cli::positiveNumber());
  cap->add_flag("--colour", co.scene.colour, "RGB materials and light colours");
  cap->add_option("--focal", co.focal, "render the spheres through a pinhole of this focal length (pixels; the object stays orthographic)")
      ->check(clps::cli::positiveNumber());
  cap->add_option("--sphere-radius", co.sphereRadius, "the spheres' radius in pixels (default 0.4 x size)")
      ->check(clps::cli::positiveNumber());
  cap->add_option("--light-radius", co.lightRadius, "angular radius of each light seen in the mirror (degrees, (0, 20], default 2.5)")
      ->check(clps::cli::numberIn(0, 20, true));
  cap->add_option("--threads", co.scene.threads, "render threads (default: all cores)")->check(clps::cli::integerIn(0, 1024));
  cap->callback([&] { chosen = [&] { return runCapture(co); }; });

  MeshSceneCommand mo;
  CLI::App* mesh = app.add_subcommand("mesh-scene", "render a path-traced scene of meshes into a new folder (DiLiGenT layout)");
  mesh->add_option("out", mo.out, "output folder (must not exist)")->required();
  mesh->add_option("--meshes", mo.meshes, "mesh files or folders of them (OBJ, PLY, STL, OFF, ...)")->required();
  mesh->add_option("--seed", mo.seed, "scene seed (meshes, placement, materials, lights)");
  mesh->add_option("--size", mo.size, "image side in pixels, 16 to 4096 (default 256)")->check(clps::cli::integerIn(16, kMaxSize));
  mesh->add_option("--lights", mo.lights, "number of lights, uniform over the hemisphere (default 96)")
      ->check(clps::cli::integerIn(1, 100000));
  mesh->add_option("--cap", mo.cap, "spread the lights uniformly within this angle of the view axis (degrees, (0, 90])")
      ->check(clps::cli::numberIn(0, 90, true));
  mesh->add_option("--light-file", mo.lightFile, "render under these directions (rows 'x y z', e.g. light_directions.txt)");
  mesh->add_option("--paths", mo.paths, "paths per pixel for the inter-reflections (default 16)")->check(clps::cli::integerIn(0, 100000));
  mesh->add_option("--bounces", mo.bounces, "indirect bounces per path (default 2)")->check(clps::cli::integerIn(0, 64));
  mesh->add_option("--threads", mo.threads, "render threads (default: all cores)")->check(clps::cli::integerIn(0, 1024));
  mesh->callback([&] { chosen = [&] { return runMeshScene(mo); }; });

  clps::removeTemporariesOnSignal();
  return clps::cli::run(app, argc, argv, [&] { return chosen ? chosen() : 0; });
}
