// Whole scenes rendered to disk: the DiLiGenT layout (through clps::ps's writers, so every tool
// here reads them), the CyclesPS layout (writer for tests, reader for users who have CyclesPS),
// and the fixed synthetic test suite.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "clps/ps/dataset_io.hpp"
#include "clps/ps/observation_map.hpp"
#include "clps/render/geometry.hpp"
#include "clps/render/mesh_scene.hpp"
#include "clps/render/renderer.hpp"

namespace clps::render {

// Everything that defines one scene on disk.
struct SceneRequest {
  SceneDescription geometry;
  int width = 256, height = 256;
  std::vector<Vec3> lights;           // directions as rendered
  double minIntensity = 1, maxIntensity = 1;  // per-light intensities drawn in this range
  bool colour = false;                // independent per-channel light colours and RGB output
  RenderOptions render;
  bool edgeSubSamples = true;
  float ambient = 0;                  // times the pixel's diffuse albedo and the mean intensity
  SensorModel sensor;                 // its exposure is replaced when autoExposure is on
  bool autoExposure = true;
  double exposureQuantile = 0.995, exposureLevel = 0.9;  // that quantile of object values -> that level
  double calibrationDegrees = 0;      // written directions: rendered ones moved by ~this (Gaussian)
  double calibrationIntensity = 0;    // written intensities: relative Gaussian error
  uint64_t seed = 1;                  // noise, intensities and calibration errors
  int threads = 0;
  // A mesh scene (mesh_scene.hpp) rendered by the path tracer instead of `geometry`; its
  // width and height are the image's.
  std::shared_ptr<const MeshScene> mesh;
  PathTracing tracing;
};

// A scene as clps-render scene and the Python package's clps.render_scene describe it (the tool's
// options, docs/samples.md); sceneRequest checks every value (clps::Error naming the option as
// the tool spells it, e.g. "--lights must be >= 1") and builds the request.
constexpr int kMaxSceneSize = 4096;
struct SceneOptions {
  std::string shape = "random", material = "mixed", lightFile;
  uint64_t seed = 1;
  int size = 256, lights = 96, bits = 16, threads = 0;
  double cap = 0, jitter = 0, minIntensity = 1, maxIntensity = 1, ambient = 0, calibration = 0, calibrationIntensity = 0;
  double fullWell = 0, readNoise = 0;
  bool colour = false, noShadows = false, noInterreflections = false, noSaturation = false;
};
SceneRequest sceneRequest(const SceneOptions& options);

struct RenderedScene {
  ps::SceneToWrite scene;  // images [n][h][w][3] in [0, 1], WRITTEN directions and intensities
  std::vector<Vec3> renderedDirections;
  SurfaceGrid grid;
  double exposure = 1;
};
RenderedScene renderScene(const SceneRequest& request);

// The scene as clps::ps sees a loaded folder (grey = mean over channels of value / intensity).
ps::PhotometricData toPhotometricData(const ps::SceneToWrite& scene, const std::string& name = "rendered");

// ---- CyclesPS layout ----------------------------------------------------------------------
// <root>/PRPS/<shape>/gt_normal.tif   16-bit RGB, value = (n + 1) / 2 * 65535, R G B = x y z
//                     light.txt       one "x y z" line per image (unit intensity)
//                     images_<set>/%05d.tif   16-bit RGB, from 00000
//                     inboundary.png, onboundary.png   the mask's interior and its outline
//                     (a mask pixel with a 4-neighbour outside the mask); mask = their union.
// The reader accepts an object folder (…/PRPS/<shape>) and the image set name ("specular",
// "metallic", "diffuse", or a full "images_..." folder name).
void writeCyclesPsObject(const std::filesystem::path& objectFolder, const std::string& set, const ps::SceneToWrite& scene);
ps::PhotometricData readCyclesPsObject(const std::filesystem::path& objectFolder, const std::string& set);

// ---- the synthetic test suite --------------------------------------------------------------
// Three held-out shapes (sphere, turtle, bowl) x (specular, metallic: 100 Voronoi cells of the
// CyclesPS families) x (17, 305 lights spread uniformly over the hemisphere, and a DiLiGenT-like
// 96 within 43 degrees or the directions of `diligentLights` when given), from fixed seeds
// disjoint from the training streams. Folders <out>/<shape>_<material>_<lights>/ in the DiLiGenT
// layout, and <out>/suite.json listing them.
struct SuiteEntry {
  std::string name;
  SuiteShape shape;
  MaterialFamily family;
  std::string lightSet;  // "17", "305", "diligent96"
};
std::vector<SuiteEntry> suiteEntries();
SceneRequest suiteRequest(const SuiteEntry& entry, int size, const std::vector<Vec3>& diligentLights);

}  // namespace clps::render
