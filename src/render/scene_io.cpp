#include "clps/render/scene_io.hpp"

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <random>
#include <sstream>

#include "clps/render/lights.hpp"
#include "clps/render/random.hpp"
#include "clps/util/atomic_file.hpp"
#include "clps/util/paths.hpp"

namespace clps::render {
namespace fs = std::filesystem;

namespace {

// A mesh scene's images as renderAll gives a height-field scene's: [L][H][W][channels], light
// intensities applied, the ambient term added; `grid` gets its mask and normals.
RenderedImages renderMeshImages(const MeshScene& scene, const LightSet& lights, PathTracing tracing, int channels,
                                float ambient, int threads, uint64_t seed, SurfaceGrid& grid) {
  tracing.channels = channels;
  tracing.threads = threads;
  const MeshRender m = MeshSceneRenderer(scene).render(lights.directions, tracing, seed);
  grid.width = m.width, grid.height = m.height;
  grid.mask = m.mask;
  grid.normal = m.normals;
  grid.depth = m.depth;
  double meanIntensity = 0;
  for (const auto& in : lights.intensities) meanIntensity += (in[0] + in[1] + in[2]) / 3.0;
  meanIntensity /= std::max<size_t>(1, lights.size());
  RenderedImages images;
  images.width = m.width, images.height = m.height, images.channels = channels;
  const size_t plane = static_cast<size_t>(m.width) * m.height, L = lights.size();
  images.values.resize(L * plane * channels);
  for (size_t p = 0; p < plane; ++p)
    for (size_t j = 0; j < L; ++j)
      for (int c = 0; c < channels; ++c)
        images.values[(j * plane + p) * channels + c] =
            lights.intensities[j][c] * m.values[(p * L + j) * channels + c] +
            ambient * static_cast<float>(meanIntensity) * m.diffuseAlbedo[p][c];
  return images;
}

}  // namespace

RenderedScene renderScene(const SceneRequest& q) {
  if (q.lights.empty()) throw clps::Error("renderScene: no lights");
  if (q.width < 1 || q.height < 1) throw clps::Error("renderScene: empty image size");
  RenderedScene out;
  Rng rng(hashSeed(q.seed, 0x11647));
  LightSet lights;
  lights.directions = q.lights;
  const int channels = q.colour ? 3 : 1;
  RenderedImages images;
  if (q.mesh) {
    if (q.mesh->width != q.width || q.mesh->height != q.height) throw clps::Error("renderScene: the mesh scene's size is not the image's");
    lights.intensities = randomIntensities(q.lights.size(), q.minIntensity, q.maxIntensity, q.colour, rng);
    images = renderMeshImages(*q.mesh, lights, q.tracing, channels, q.ambient, q.threads, hashSeed(q.seed, 0x9a7b), out.grid);
  } else {
    out.grid = rasterise(q.geometry, q.width, q.height, 0, q.edgeSubSamples);
    lights.intensities = randomIntensities(q.lights.size(), q.minIntensity, q.maxIntensity, q.colour, rng);
    images = renderAll(out.grid, lights, q.render, channels, q.ambient, q.threads);
  }
  SensorModel sensor = q.sensor;
  if (q.autoExposure) sensor.exposure = exposureForQuantile(images, out.grid.mask, q.exposureQuantile, q.exposureLevel);
  out.exposure = sensor.exposure;
  applySensor(images, sensor, hashSeed(q.seed, 0x5e75));
  // Written lights: the rendered ones with the calibration error.
  auto& s = out.scene;
  s.width = q.width, s.height = q.height;
  const size_t n = q.lights.size(), plane = static_cast<size_t>(q.width) * q.height;
  out.renderedDirections = q.lights;
  for (size_t j = 0; j < n; ++j) {
    Vec3 d = perturbDirection(q.lights[j], q.calibrationDegrees, rng);
    if (d.z <= 0.01f) d = q.lights[j];
    s.directions.insert(s.directions.end(), {d.x, d.y, d.z});
    for (int c = 0; c < 3; ++c)
      s.intensities.push_back(lights.intensities[j][c] *
                              static_cast<float>(std::max(0.5, 1 + q.calibrationIntensity * rng.normal())));
  }
  s.images.resize(n * plane * 3);
  for (size_t j = 0; j < n; ++j)
    for (size_t p = 0; p < plane; ++p)
      for (int c = 0; c < 3; ++c) s.images[(j * plane + p) * 3 + c] = images.values[(j * plane + p) * channels + (channels == 3 ? c : 0)];
  s.mask = out.grid.mask;
  s.normals.assign(plane * 3, 0.0f);
  for (size_t p = 0; p < plane; ++p)
    if (out.grid.mask[p]) {
      s.normals[3 * p] = out.grid.normal[p].x, s.normals[3 * p + 1] = out.grid.normal[p].y;
      s.normals[3 * p + 2] = out.grid.normal[p].z;
    }
  return out;
}

ps::PhotometricData toPhotometricData(const ps::SceneToWrite& s, const std::string& name) {
  ps::PhotometricData d;
  d.width = s.width, d.height = s.height, d.name = name;
  const size_t n = s.directions.size() / 3, plane = static_cast<size_t>(s.width) * s.height;
  d.lights = s.directions;
  d.images.resize(n * plane);
  for (size_t j = 0; j < n; ++j)
    for (size_t p = 0; p < plane; ++p) {
      double grey = 0;
      for (int c = 0; c < 3; ++c) grey += s.images[(j * plane + p) * 3 + c] / s.intensities[3 * j + c];
      d.images[j * plane + p] = static_cast<float>(grey / 3);
    }
  d.mask = s.mask;
  d.normals = s.normals;
  d.checkConsistent();
  return d;
}

// ---- CyclesPS ---------------------------------------------------------------------------

namespace {

// 16-bit RGB TIFF written atomically (OpenCV stores B, G, R: the channels are swapped here).
void writeTiff16(const fs::path& path, const float* rgb, int width, int height) {
  cv::Mat m(height, width, CV_16UC3);
  for (int r = 0; r < height; ++r)
    for (int c = 0; c < width; ++c)
      for (int k = 0; k < 3; ++k) {
        const float v = std::clamp(rgb[(static_cast<size_t>(r) * width + c) * 3 + k], 0.0f, 1.0f);
        m.at<cv::Vec3w>(r, c)[2 - k] = static_cast<uint16_t>(std::lround(v * 65535.0f));
      }
  writeFileAtomically(path, ps::encodeImage(".tif", m));
}

void writeMask(const fs::path& path, const std::vector<uint8_t>& mask, int width, int height) {
  ps::writeMaskPng(path, mask, width, height);
}

std::string imagesFolder(const std::string& set) {
  return set.rfind("images_", 0) == 0 ? set : "images_" + set;
}

}  // namespace

void writeCyclesPsObject(const fs::path& folder, const std::string& set, const ps::SceneToWrite& s) {
  const int w = s.width, h = s.height;
  const size_t n = s.directions.size() / 3, plane = static_cast<size_t>(w) * h;
  if (paths::exists(folder / imagesFolder(set))) throw clps::Error((folder / imagesFolder(set)).string() + ": already exists");
  paths::createFolders(folder);
  const fs::path tmp = folder / (".tmp-" + std::to_string(getpid()) + "-" + imagesFolder(set));
  paths::createFolders(tmp);
  try {
    char name[32];
    std::vector<float> rgb(plane * 3);
    for (size_t j = 0; j < n; ++j) {
      // CyclesPS lights have unit intensity: divide each channel by the written intensity.
      for (size_t p = 0; p < plane; ++p)
        for (int c = 0; c < 3; ++c) rgb[3 * p + c] = s.images[(j * plane + p) * 3 + c] / s.intensities[3 * j + c];
      std::snprintf(name, sizeof name, "%05zu.tif", j);
      writeTiff16(tmp / name, rgb.data(), w, h);
    }
    std::error_code ec;
    fs::rename(tmp, folder / imagesFolder(set), ec);
    if (ec) throw clps::Error("cannot move " + tmp.string() + ": " + ec.message());
  } catch (...) {
    std::error_code ignored;
    fs::remove_all(tmp, ignored);
    throw;
  }
  std::ostringstream lights;
  char line[96];
  for (size_t j = 0; j < n; ++j) {
    std::snprintf(line, sizeof line, "%.6f %.6f %.6f\n", s.directions[3 * j], s.directions[3 * j + 1], s.directions[3 * j + 2]);
    lights << line;
  }
  writeFileAtomically(folder / "light.txt", lights.str());
  std::vector<float> nrm(plane * 3);
  for (size_t p = 0; p < plane; ++p)
    for (int c = 0; c < 3; ++c) nrm[3 * p + c] = s.mask[p] ? (s.normals[3 * p + c] + 1) / 2 : 0.0f;
  writeTiff16(folder / "gt_normal.tif", nrm.data(), w, h);
  std::vector<uint8_t> in(plane, 0), on(plane, 0);
  for (int r = 0; r < h; ++r)
    for (int c = 0; c < w; ++c) {
      const size_t p = static_cast<size_t>(r) * w + c;
      if (!s.mask[p]) continue;
      bool outline = false;
      const int nb[4][2] = {{-1, 0}, {1, 0}, {0, -1}, {0, 1}};
      for (const auto& d : nb) {
        const int rr = r + d[0], cc = c + d[1];
        if (rr < 0 || cc < 0 || rr >= h || cc >= w || !s.mask[static_cast<size_t>(rr) * w + cc]) outline = true;
      }
      (outline ? on : in)[p] = 1;
    }
  writeMask(folder / "inboundary.png", in, w, h);
  writeMask(folder / "onboundary.png", on, w, h);
}

ps::PhotometricData readCyclesPsObject(const fs::path& folder, const std::string& set) {
  const fs::path lightFile = folder / "light.txt", normalFile = folder / "gt_normal.tif";
  const fs::path images = folder / imagesFolder(set);
  if (!paths::exists(lightFile)) throw ps::InputError(lightFile.string() + ": cannot open (not a CyclesPS object folder?)");
  std::vector<int> lines;
  ps::PhotometricData d;
  d.lights = ps::parseNumberRows(ps::readTextFile(lightFile), lightFile.string(), 3, &lines);
  ps::checkLightDirections(d.lights, lightFile.string(), d.warnings, lines);
  const int n = d.numLights();
  if (n == 0) throw ps::InputError(lightFile.string() + ": no lights");
  if (!paths::isFolder(images)) throw ps::InputError(images.string() + ": no such image folder");
  d.name = folder.filename().string() + "/" + imagesFolder(set);
  char name[32];
  for (int j = 0; j < n; ++j) {
    std::snprintf(name, sizeof name, "%05d.tif", j);
    const fs::path file = images / name;
    const ps::FloatImage img = ps::readImage(file);
    if (j == 0) {
      d.width = img.width, d.height = img.height;
      d.images.resize(static_cast<size_t>(n) * d.pixels());
    } else if (img.width != d.width || img.height != d.height) {
      throw ps::InputError(file.string() + ": " + std::to_string(img.width) + " x " + std::to_string(img.height) +
                           ", the first image is " + std::to_string(d.width) + " x " + std::to_string(d.height));
    }
    for (size_t p = 0; p < d.pixels(); ++p) {
      double grey = 0;
      for (int c = 0; c < img.channels; ++c) grey += img.data[p * img.channels + c];
      d.images[j * d.pixels() + p] = static_cast<float>(grey / img.channels);
    }
    d.imageFiles.push_back(file.string());
  }
  const auto inside = ps::readMask(folder / "inboundary.png", d.width, d.height);
  const auto outline = ps::readMask(folder / "onboundary.png", d.width, d.height);
  d.mask.resize(d.pixels());
  for (size_t p = 0; p < d.pixels(); ++p) d.mask[p] = (inside[p] || outline[p]) ? 1 : 0;
  if (paths::exists(normalFile)) {
    const ps::FloatImage nm = ps::readImage(normalFile);
    if (nm.width != d.width || nm.height != d.height || nm.channels != 3)
      throw ps::InputError(normalFile.string() + ": expected a " + std::to_string(d.width) + " x " +
                           std::to_string(d.height) + " RGB image");
    d.normals.assign(d.pixels() * 3, 0.0f);
    for (size_t p = 0; p < d.pixels(); ++p) {
      if (!d.mask[p]) continue;
      Vec3 v{2 * nm.data[3 * p] - 1, 2 * nm.data[3 * p + 1] - 1, 2 * nm.data[3 * p + 2] - 1};
      v = v.normalized();
      d.normals[3 * p] = v.x, d.normals[3 * p + 1] = v.y, d.normals[3 * p + 2] = v.z;
    }
  }
  d.checkConsistent();
  return d;
}

// ---- suite --------------------------------------------------------------------------------

std::vector<SuiteEntry> suiteEntries() {
  std::vector<SuiteEntry> out;
  const std::pair<SuiteShape, const char*> shapes[] = {
      {SuiteShape::Sphere, "sphere"}, {SuiteShape::Turtle, "turtle"}, {SuiteShape::Bowl, "bowl"}};
  const std::pair<MaterialFamily, const char*> families[] = {{MaterialFamily::Specular, "specular"},
                                                             {MaterialFamily::Metallic, "metallic"}};
  for (const auto& s : shapes)
    for (const auto& f : families)
      for (const char* l : {"17", "305", "diligent96"})
        out.push_back({std::string(s.second) + "_" + f.second + "_" + l, s.first, f.first, l});
  return out;
}

SceneRequest suiteRequest(const SuiteEntry& e, int size, const std::vector<Vec3>& diligentLights) {
  constexpr uint64_t kSuiteSeed = 0x7e575017e0001ull;  // its own hash domain: not a training stream
  SceneRequest q;
  q.width = q.height = size;
  q.geometry = suiteShape(e.shape, size);
  // 100 material cells over the object (CyclesPS' test set), the same for every light set.
  Rng rng(hashSeed(kSuiteSeed, static_cast<uint64_t>(e.shape), static_cast<uint64_t>(e.family)));
  for (auto& s : q.geometry.shapes) {
    s.material.materials.clear();
    s.material.sites.clear();
  }
  MaterialField field;
  SceneSampling sampling;
  sampling.family = e.family;
  for (int i = 0; i < 100; ++i) {
    field.sites.push_back({static_cast<float>(rng.uniform(-0.5, 0.5) * size), static_cast<float>(rng.uniform(-0.5, 0.5) * size)});
    field.materials.push_back(sampleMaterial(e.family, rng, false));
  }
  for (auto& s : q.geometry.shapes) s.material = field;
  if (e.lightSet == "diligent96") {
    q.lights = diligentLights.empty() ? uniformCap(96, 43, 0.3) : diligentLights;
  } else {
    Rng none(0);
    q.lights = uniformHemisphere(std::stoi(e.lightSet), 0, 0, none, 1.0);
  }
  q.sensor.bits = 16;
  uint64_t nameHash = 1469598103934665603ull;  // FNV-1a: stable everywhere, unlike std::hash
  for (char ch : e.name) nameHash = (nameHash ^ static_cast<unsigned char>(ch)) * 1099511628211ull;
  q.seed = hashSeed(kSuiteSeed, nameHash);
  return q;
}

// ---- a scene from the tool's options ----------------------------------------------------

// Bounds that keep a scene in memory: the float images of all its lights (4 GiB).
constexpr double kMaxImageBytes = 4.0 * (1ull << 30);

namespace {
SuiteShape parseShape(const std::string& s) {
  if (s == "sphere") return SuiteShape::Sphere;
  if (s == "turtle") return SuiteShape::Turtle;
  if (s == "bowl") return SuiteShape::Bowl;
  throw clps::Error("unknown shape '" + s + "' (expected random, sphere, turtle or bowl)");
}
}  // namespace

SceneRequest sceneRequest(const SceneOptions& o) {
  // The tool's option checks (CLI11 validators there), repeated for callers that are not the tool.
  auto require = [](bool ok, const std::string& message) {
    if (!ok) throw clps::Error(message);
  };
  require(o.size >= 8 && o.size <= kMaxSceneSize, "--size must be 8 to " + std::to_string(kMaxSceneSize));
  require(o.cap >= 0 && o.cap <= 90, "--cap must be in (0, 90] degrees (0: the whole hemisphere)");
  require(o.jitter >= 0 && o.jitter <= 90, "--jitter must be in [0, 90] degrees");
  require(o.minIntensity > 0 && o.maxIntensity > 0, "--min-intensity and --max-intensity must be positive");
  require(o.ambient >= 0 && o.fullWell >= 0 && o.readNoise >= 0 && o.calibration >= 0 && o.calibrationIntensity >= 0,
          "--ambient, --full-well, --read-noise, --calibration-error and --intensity-error must be >= 0");
  require(o.threads >= 0 && o.threads <= 1024, "--threads must be 0 to 1024");

  SceneRequest q;
  q.width = q.height = o.size;
  SceneSampling sampling;
  sampling.family = parseMaterialFamily(o.material);
  sampling.colour = o.colour;
  Rng rng(hashSeed(o.seed, 0x5ce7e));
  if (o.shape == "random") {
    q.geometry = sampleScene(rng, o.size, sampling);
  } else {
    q.geometry = suiteShape(parseShape(o.shape), o.size);
    for (auto& s : q.geometry.shapes) s.material = sampleMaterialField(rng, 0, 0, 0.5f * o.size, sampling);
  }
  if (o.lights < 1 && o.lightFile.empty()) throw clps::Error("--lights must be >= 1");
  if (o.lights > 100000 && o.lightFile.empty()) throw clps::Error("--lights must be at most 100000");
  if (!o.lightFile.empty()) {
    q.lights = readLightDirections(o.lightFile);
  } else if (o.cap > 0) {
    q.lights = uniformCap(o.lights, o.cap, rng.uniform(0, 2 * M_PI));
  } else {
    q.lights = uniformHemisphere(o.lights, rng.uniform(0, 2 * M_PI), o.jitter, rng);
  }
  const double bytes = double(q.lights.size()) * o.size * o.size * 3 * sizeof(float);
  if (bytes > kMaxImageBytes)
    throw clps::Error("--size " + std::to_string(o.size) + " with " + std::to_string(q.lights.size()) + " lights needs " +
                      std::to_string(static_cast<long long>(bytes / (1 << 20))) + " MiB of images, more than the " +
                      std::to_string(static_cast<long long>(kMaxImageBytes / (1 << 20))) + " MiB allowed");
  if (o.bits != 8 && o.bits != 16) throw clps::Error("--bits must be 8 or 16");
  if (o.minIntensity > o.maxIntensity)
    throw clps::Error("--min-intensity " + std::to_string(o.minIntensity) + " is above --max-intensity " +
                      std::to_string(o.maxIntensity));
  q.minIntensity = o.minIntensity, q.maxIntensity = o.maxIntensity;
  q.colour = o.colour;
  q.render.castShadows = !o.noShadows;
  q.render.interreflections = !o.noInterreflections;
  q.ambient = static_cast<float>(o.ambient);
  q.sensor.bits = o.bits;
  q.sensor.fullWell = o.fullWell;
  q.sensor.readNoise = o.readNoise;
  if (o.noSaturation) q.exposureQuantile = 1.0, q.exposureLevel = 0.95;
  q.calibrationDegrees = o.calibration;
  q.calibrationIntensity = o.calibrationIntensity;
  q.seed = o.seed;
  q.threads = o.threads;
  return q;
}

}  // namespace clps::render
