#include "clps/ps/surface_outputs.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <string>

#include "clps/ps/dataset_io.hpp"
#include "clps/ps/outputs.hpp"
#include "clps/runtime/error.hpp"
#include "clps/util/atomic_file.hpp"

namespace clps::ps {
namespace {

size_t at(const Surface& s, int row, int col) { return static_cast<size_t>(row) * s.width + col; }

// The depth's range over the surface.
std::array<double, 2> zRange(const Surface& s) {
  double lo = INFINITY, hi = -INFINITY;
  for (const float v : s.z)
    if (!std::isnan(v)) lo = std::min<double>(lo, v), hi = std::max<double>(hi, v);
  return {lo, hi};
}

template <typename T>
void append(std::string& out, T v) {
  char b[sizeof(T)];
  std::memcpy(b, &v, sizeof(T));  // the build is little-endian (x86-64, aarch64): PLY's order
  out.append(b, sizeof(T));
}

}  // namespace

std::string encodeDepthNpy(const Surface& s) {
  return encodeNpy(s.z, {static_cast<size_t>(s.height), static_cast<size_t>(s.width)});
}

std::string encodeDepthPng16(const Surface& s, DepthPngScale& k) {
  const auto [lo, hi] = zRange(s);
  k.scale = hi > lo ? (hi - lo) / 65534.0 : 1.0;
  k.offset = lo - k.scale;  // value 1 is the lowest point, 0 is reserved for "outside"
  std::vector<float> v(s.z.size(), 0.0f);
  for (size_t p = 0; p < v.size(); ++p)
    if (!std::isnan(s.z[p])) v[p] = static_cast<float>((s.z[p] - k.offset) / k.scale / 65535.0);
  return encodePng(v.data(), s.width, s.height, 1, 16);
}

std::string encodeShadedDepthPng(const Surface& s, double yawDegrees) {
  // The mesh's triangles (two per 2 x 2 block of surface pixels) turned about the vertical axis
  // through the surface's centroid, drawn by the orthographic camera with a depth buffer, each
  // lit by its own normal: what the depth says about the shape, not what the normals said.
  std::vector<std::array<double, 3>> pt(s.z.size());
  double centre[3] = {0, 0, 0};
  size_t count = 0;
  for (int r = 0; r < s.height; ++r)
    for (int c = 0; c < s.width; ++c)
      if (s.inside(r, c)) {
        const auto p = s.point(r, c);
        pt[at(s, r, c)] = {p[0], p[1], p[2]};
        for (int k = 0; k < 3; ++k) centre[k] += p[k];
        ++count;
      }
  for (double& v : centre) v /= std::max<size_t>(count, 1);
  const double yaw = yawDegrees * M_PI / 180, cy = std::cos(yaw), sy = std::sin(yaw);
  // Perspective surfaces are in units of d / f pixels at their median distance f: about pixels.
  for (auto& p : pt) {
    const double x = p[0] - centre[0], z = p[2] - centre[2];
    p = {cy * x + sy * z + 0.5 * (s.width - 1), 0.5 * (s.height - 1) - (p[1] - centre[1]), -sy * x + cy * z};
  }
  const double len = std::sqrt(1 + 1 + 1.5 * 1.5);
  const double light[3] = {-1 / len, 1 / len, 1.5 / len};  // from the upper left, toward the camera
  std::vector<float> grey(s.z.size(), 0.0f);
  std::vector<double> zbuf(s.z.size(), -INFINITY);
  auto triangle = [&](const std::array<double, 3>& a, const std::array<double, 3>& b, const std::array<double, 3>& c) {
    // Face normal in (x right, y up, z toward the camera); p holds (column, row, z).
    const double u[3] = {b[0] - a[0], a[1] - b[1], b[2] - a[2]}, v[3] = {c[0] - a[0], a[1] - c[1], c[2] - a[2]};
    double n[3] = {u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]};
    const double nl = std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
    if (!(nl > 0)) return;
    const float shade = static_cast<float>(0.08 + 0.92 * std::max(0.0, (n[0] * light[0] + n[1] * light[1] + n[2] * light[2]) / nl));
    const int c0 = std::max(0, static_cast<int>(std::floor(std::min({a[0], b[0], c[0]})))),
              c1 = std::min(s.width - 1, static_cast<int>(std::ceil(std::max({a[0], b[0], c[0]})))),
              r0 = std::max(0, static_cast<int>(std::floor(std::min({a[1], b[1], c[1]})))),
              r1 = std::min(s.height - 1, static_cast<int>(std::ceil(std::max({a[1], b[1], c[1]}))));
    const double area = (b[0] - a[0]) * (c[1] - a[1]) - (c[0] - a[0]) * (b[1] - a[1]);
    if (std::fabs(area) < 1e-12) return;
    for (int r = r0; r <= r1; ++r)
      for (int col = c0; col <= c1; ++col) {
        const double wb = ((col - a[0]) * (c[1] - a[1]) - (c[0] - a[0]) * (r - a[1])) / area;
        const double wc = ((b[0] - a[0]) * (r - a[1]) - (col - a[0]) * (b[1] - a[1])) / area, wa = 1 - wb - wc;
        if (wa < -1e-9 || wb < -1e-9 || wc < -1e-9) continue;
        const double z = wa * a[2] + wb * b[2] + wc * c[2];
        if (z > zbuf[at(s, r, col)]) zbuf[at(s, r, col)] = z, grey[at(s, r, col)] = shade;
      }
  };
  for (int r = 0; r + 1 < s.height; ++r)
    for (int c = 0; c + 1 < s.width; ++c)
      if (s.inside(r, c) && s.inside(r, c + 1) && s.inside(r + 1, c) && s.inside(r + 1, c + 1)) {
        triangle(pt[at(s, r, c)], pt[at(s, r + 1, c)], pt[at(s, r + 1, c + 1)]);
        triangle(pt[at(s, r, c)], pt[at(s, r + 1, c + 1)], pt[at(s, r, c + 1)]);
      }
  return encodePng(grey.data(), s.width, s.height, 1, 8);
}

Mesh buildMesh(const Surface& s, const std::vector<float>& normals, const std::vector<float>& albedo) {
  const size_t plane = static_cast<size_t>(s.width) * s.height;
  if (normals.size() != 3 * plane || (!albedo.empty() && albedo.size() != plane))
    throw Error("the mesh's normals or albedo do not match the surface (" + std::to_string(s.width) + " x " +
                std::to_string(s.height) + ")");
  Mesh m;
  std::vector<int> vertex(plane, -1);
  for (size_t p = 0; p < plane; ++p)
    if (s.component[p] >= 0) {
      vertex[p] = static_cast<int>(m.pixel.size());
      m.pixel.push_back(static_cast<int32_t>(p));
    }
  for (int r = 0; r + 1 < s.height; ++r)
    for (int c = 0; c + 1 < s.width; ++c) {
      const int a = vertex[at(s, r, c)], b = vertex[at(s, r, c + 1)], cl = vertex[at(s, r + 1, c)], d = vertex[at(s, r + 1, c + 1)];
      if (a < 0 || b < 0 || cl < 0 || d < 0) continue;
      m.faces.insert(m.faces.end(), {a, cl, d});  // top-left, bottom-left, bottom-right: counter-clockwise from +z
      m.faces.insert(m.faces.end(), {a, d, b});
    }
  float white = 1;
  if (!albedo.empty()) {
    std::vector<float> v;
    for (const int32_t p : m.pixel)
      if (std::isfinite(albedo[p])) v.push_back(albedo[p]);
    if (!v.empty()) {
      const size_t q = std::min(v.size() - 1, static_cast<size_t>(0.99 * v.size()));
      std::nth_element(v.begin(), v.begin() + q, v.end());
      white = v[q] > 0 ? v[q] : 1;
    }
  }
  for (const int32_t p : m.pixel) {
    for (const float v : s.point(p / s.width, p % s.width)) m.vertices.push_back(v);
    for (int i = 0; i < 3; ++i) m.normals.push_back(normals[3 * p + i]);
    if (!albedo.empty()) {
      const float a = std::isfinite(albedo[p]) ? albedo[p] / white : 0.0f;
      m.grey.push_back(static_cast<uint8_t>(std::lround(255.0f * std::clamp(a, 0.0f, 1.0f))));
    }
  }
  return m;
}

std::string encodePlyMesh(const Surface& s, const std::vector<float>& normals, const std::vector<float>& albedo,
                          MeshCounts& k) {
  const Mesh m = buildMesh(s, normals, albedo);
  k = {m.pixel.size(), m.faces.size() / 3};
  std::string out = "ply\nformat binary_little_endian 1.0\ncomment clps: integrated surface, camera coordinates "
                    "(x right, y up, z toward the camera)\nelement vertex " + std::to_string(k.vertices) +
                    "\nproperty float x\nproperty float y\nproperty float z\nproperty float nx\nproperty float ny\n"
                    "property float nz\n";
  if (!albedo.empty()) out += "property uchar red\nproperty uchar green\nproperty uchar blue\n";
  out += "element face " + std::to_string(k.faces) + "\nproperty list uchar int vertex_indices\nend_header\n";
  out.reserve(out.size() + k.vertices * 27 + k.faces * 13);
  for (size_t v = 0; v < k.vertices; ++v) {
    for (int i = 0; i < 3; ++i) append(out, m.vertices[3 * v + i]);
    for (int i = 0; i < 3; ++i) append(out, m.normals[3 * v + i]);
    if (!albedo.empty())
      for (int i = 0; i < 3; ++i) append(out, m.grey[v]);
  }
  for (size_t f = 0; f < k.faces; ++f) {
    append(out, static_cast<uint8_t>(3));
    for (int i = 0; i < 3; ++i) append(out, m.faces[3 * f + i]);
  }
  return out;
}

SurfaceFiles encodeSurfaceFiles(const Surface& s, const IntegrationOptions& o, const std::vector<float>& normals,
                                const std::vector<float>& albedo, bool withMesh, double shadedYawDegrees) {
  SurfaceFiles out;
  nlohmann::json& j = out.record;
  j["method"] = integrationMethodName(o.method);
  if (o.method == IntegrationMethod::Bilateral) j["k"] = o.k;
  if (s.camera.perspective())
    j["camera"] = {{"model", "perspective"}, {"focal_px", s.camera.focal}, {"principal_point", {s.camera.cx, s.camera.cy}},
                   {"z", "-distance; each component scaled so that its median distance is the focal length"}};
  else
    j["camera"] = {{"model", "orthographic"}, {"z", "height toward the camera in pixels; each component's mean is 0"}};
  size_t pixels = 0;
  for (const int c : s.component) pixels += c >= 0;
  j["pixels"] = pixels;
  j["components"] = s.components;
  j["iterations"] = s.iterations;
  j["seconds"] = s.seconds;
  const auto [lo, hi] = zRange(s);
  j["z_range"] = {lo, hi};
  out.files.push_back({"depth.npy", encodeDepthNpy(s)});
  DepthPngScale k;
  out.files.push_back({"depth16.png", encodeDepthPng16(s, k)});
  j["depth16_png"] = {{"scale", k.scale}, {"offset", k.offset}, {"formula", "z = offset + scale * value; value 0: outside"}};
  out.files.push_back({"depth_shaded.png", encodeShadedDepthPng(s, shadedYawDegrees)});
  if (withMesh) {
    MeshCounts m;
    out.files.push_back({"mesh.ply", encodePlyMesh(s, normals, albedo, m)});
    j["mesh"] = {{"file", "mesh.ply"}, {"vertices", m.vertices}, {"faces", m.faces}, {"colours", !albedo.empty()}};
  }
  out.files.push_back({"depth.json", j.dump(2) + "\n"});
  return out;
}

nlohmann::json writeSurfaceFiles(const std::filesystem::path& folder, const Surface& s, const IntegrationOptions& o,
                                 const std::vector<float>& normals, const std::vector<float>& albedo, bool withMesh,
                                 double shadedYawDegrees) {
  SurfaceFiles f = encodeSurfaceFiles(s, o, normals, albedo, withMesh, shadedYawDegrees);
  writeOutputFiles(folder, f.files);
  return f.record;
}

}  // namespace clps::ps
