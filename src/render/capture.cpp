#include "clps/render/capture.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <nlohmann/json.hpp>
#include <thread>

#include "clps/ps/dataset_io.hpp"
#include "clps/ps/outputs.hpp"
#include "clps/runtime/error.hpp"
#include "clps/util/atomic_file.hpp"

namespace clps::render {
namespace fs = std::filesystem;

namespace {

using V3 = std::array<double, 3>;
double dot(const V3& a, const V3& b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }

}  // namespace

TargetImages renderCalibrationTarget(const CalibrationTarget& t, int width, int height, const LightSet& lights,
                                     double exposure) {
  if (!(t.radius > 1) || t.supersample < 1) throw Error("renderCalibrationTarget: bad sphere radius or supersampling");
  const ps::Camera cam = t.camera.resolved(width, height);
  TargetImages out;
  out.width = width, out.height = height;
  const size_t plane = static_cast<size_t>(width) * height, n = lights.size();
  out.images.assign(n * plane * 3, 0.0f);
  out.mask.assign(plane, 0);
  // Perspective: a unit sphere on the ray through the centre, at the distance that gives it the
  // angular radius atan(radius / focal).
  V3 centre{};
  if (cam.perspective()) {
    const V3 d = cam.ray(t.col, t.row);
    const double dist = 1 / std::sin(std::atan(t.radius / cam.focal));
    centre = {dist * d[0], dist * d[1], dist * d[2]};
  }
  // The normal where the view ray through (x, y) meets the sphere, and the view direction.
  auto hit = [&](double x, double y, V3& nrm, V3& view) {
    if (!cam.perspective()) {
      const double dx = (x - t.col) / t.radius, dy = (t.row - y) / t.radius, q = 1 - dx * dx - dy * dy;
      if (q < 0) return false;
      nrm = {dx, dy, std::sqrt(q)}, view = {0, 0, -1};
      return true;
    }
    view = cam.ray(x, y);
    const double b = dot(view, centre), disc = b * b - (dot(centre, centre) - 1);
    if (disc < 0) return false;
    const double s = b - std::sqrt(disc);
    nrm = {s * view[0] - centre[0], s * view[1] - centre[1], s * view[2] - centre[2]};
    return true;
  };
  std::vector<V3> dirs(n);
  for (size_t j = 0; j < n; ++j) dirs[j] = {lights.directions[j].x, lights.directions[j].y, lights.directions[j].z};
  const double cosDisc = std::cos(t.lightRadiusDeg * M_PI / 180);
  const int S = t.supersample;
  auto rowJob = [&](int r) {
    std::vector<double> acc(n * 3);
    for (int c = 0; c < width; ++c) {
      V3 nrm, view;
      const size_t p = static_cast<size_t>(r) * width + c;
      out.mask[p] = hit(c, r, nrm, view);
      std::fill(acc.begin(), acc.end(), 0.0);
      bool any = false;
      for (int i = 0; i < S; ++i)
        for (int k = 0; k < S; ++k) {
          if (!hit(c - 0.5 + (k + 0.5) / S, r - 0.5 + (i + 0.5) / S, nrm, view)) continue;
          any = true;
          if (t.kind == SphereTarget::Matte) {
            for (size_t j = 0; j < n; ++j) {
              const double cosine = std::max(0.0, dot(nrm, dirs[j]));
              for (int ch = 0; ch < 3; ++ch) acc[3 * j + ch] += t.reflectance * lights.intensities[j][ch] * cosine;
            }
            continue;
          }
          const double dn = dot(view, nrm);
          const V3 refl = {view[0] - 2 * dn * nrm[0], view[1] - 2 * dn * nrm[1], view[2] - 2 * dn * nrm[2]};
          const double room = t.environment * (2 + std::clamp(refl[1], -1.0, 1.0));
          for (size_t j = 0; j < n; ++j) {
            const bool inDisc = dot(refl, dirs[j]) >= cosDisc;
            for (int ch = 0; ch < 3; ++ch)
              acc[3 * j + ch] += t.reflectance * (inDisc ? t.lightRadiance * lights.intensities[j][ch] : room);
          }
        }
      if (!any) continue;
      for (size_t j = 0; j < n; ++j)
        for (int ch = 0; ch < 3; ++ch)
          out.images[(j * plane + p) * 3 + ch] = static_cast<float>(std::min(1.0, exposure * acc[3 * j + ch] / (S * S)));
    }
  };
  const int threads = std::max(1, static_cast<int>(std::thread::hardware_concurrency()));
  std::vector<std::thread> pool;
  for (int k = 0; k < threads; ++k)
    pool.emplace_back([&, k] {
      for (int r = k; r < height; r += threads) rowJob(r);
    });
  for (auto& th : pool) th.join();
  return out;
}

void writeRenderedCapture(const fs::path& folder, const CaptureRequest& q) {
  const RenderedScene object = renderScene(q.object);
  const auto& s = object.scene;
  const int w = s.width, h = s.height;
  const size_t n = s.directions.size() / 3, plane = static_cast<size_t>(w) * h;
  LightSet lights;
  lights.directions = q.object.lights;
  float maxIntensity = 0;
  double meanIntensity = 0;
  for (size_t j = 0; j < n; ++j) {
    lights.intensities.push_back({s.intensities[3 * j], s.intensities[3 * j + 1], s.intensities[3 * j + 2]});
    for (int c = 0; c < 3; ++c) maxIntensity = std::max(maxIntensity, s.intensities[3 * j + c]), meanIntensity += s.intensities[3 * j + c];
  }
  meanIntensity /= 3.0 * n;
  const TargetImages chrome = renderCalibrationTarget(q.chrome, w, h, lights, 1.0);
  // The matte sphere exposed so that its brightest value is 0.9: nothing saturates.
  const TargetImages matte = renderCalibrationTarget(q.matte, w, h, lights, 0.9 / (q.matte.reflectance * maxIntensity));
  char name[32];
  std::vector<std::string> names;
  for (size_t j = 0; j < n; ++j) std::snprintf(name, sizeof name, "%03zu.png", j + 1), names.push_back(name);

  writeFolderAtomically(folder, [&](const fs::path& tmp) {
    for (const char* sub : {"object", "chrome", "matte", "truth"}) fs::create_directory(tmp / sub);
    for (size_t j = 0; j < n; ++j) {
      ps::writePng16(tmp / "object" / names[j], &s.images[j * plane * 3], w, h, 3);
      ps::writePng16(tmp / "chrome" / names[j], &chrome.images[j * plane * 3], w, h, 3);
      ps::writePng16(tmp / "matte" / names[j], &matte.images[j * plane * 3], w, h, 3);
    }
    ps::writeMaskPng(tmp / "object" / "mask.png", s.mask, w, h);
    ps::writeNormalsMat(tmp / "object" / "Normal_gt.mat", s.normals, w, h);
    ps::writeMaskPng(tmp / "chrome" / "mask.png", chrome.mask, w, h);
    std::string truth = "# the rendered lights (directions, intensities scaled to mean 1)\n";
    char line[256];
    for (size_t j = 0; j < n; ++j) {
      std::snprintf(line, sizeof line, "%s %.6f %.6f %.6f %.6f %.6f %.6f\n", names[j].c_str(), s.directions[3 * j],
                    s.directions[3 * j + 1], s.directions[3 * j + 2], s.intensities[3 * j] / meanIntensity,
                    s.intensities[3 * j + 1] / meanIntensity, s.intensities[3 * j + 2] / meanIntensity);
      truth += line;
    }
    writeFileAtomically(tmp / "truth" / "lights.txt", truth);
    std::vector<float> depth(plane, std::numeric_limits<float>::quiet_NaN());
    for (size_t p = 0; p < plane; ++p)
      if (object.grid.mask[p]) depth[p] = object.grid.depth[p];
    ps::writeNpy(tmp / "truth" / "depth.npy", depth, {static_cast<size_t>(h), static_cast<size_t>(w)});
    auto sphere = [](const CalibrationTarget& t) {
      nlohmann::json j = {{"centre_px", {t.col, t.row}}, {"radius_px", t.radius}, {"reflectance", t.reflectance}};
      if (t.kind == SphereTarget::Mirror) j["light_radius_deg"] = t.lightRadiusDeg;
      return j;
    };
    nlohmann::json info = {{"size", {w, h}},
                           {"lights", n},
                           {"object_exposure", object.exposure},
                           {"focal_px", q.chrome.camera.focal},
                           {"chrome", sphere(q.chrome)},
                           {"matte", sphere(q.matte)}};
    writeFileAtomically(tmp / "truth" / "capture.json", info.dump(2) + "\n");
  });
}

}  // namespace clps::render
