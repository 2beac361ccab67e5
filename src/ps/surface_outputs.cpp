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

void writeDepthNpy(const std::filesystem::path& path, const Surface& s) {
  writeNpy(path, s.z, {static_cast<size_t>(s.height), static_cast<size_t>(s.width)});
}

DepthPngScale writeDepthPng16(const std::filesystem::path& path, const Surface& s) {
  const auto [lo, hi] = zRange(s);
  DepthPngScale k;
  k.scale = hi > lo ? (hi - lo) / 65534.0 : 1.0;
  k.offset = lo - k.scale;  // value 1 is the lowest point, 0 is reserved for "outside"
  std::vector<float> v(s.z.size(), 0.0f);
  for (size_t p = 0; p < v.size(); ++p)
    if (!std::isnan(s.z[p])) v[p] = static_cast<float>((s.z[p] - k.offset) / k.scale / 65535.0);
  writePng16(path, v.data(), s.width, s.height, 1);
  return k;
}

void writeShadedDepthPng(const std::filesystem::path& path, const Surface& s) {
  const double len = std::sqrt(1 + 1 + 1.5 * 1.5);
  const double light[3] = {-1 / len, 1 / len, 1.5 / len};  // from the upper left, toward the camera
  std::vector<float> grey(s.z.size(), 0.0f);
  for (int r = 0; r < s.height; ++r)
    for (int c = 0; c < s.width; ++c) {
      if (!s.inside(r, c)) continue;
      // Tangents from the neighbours on the surface (central where both exist, else one-sided).
      auto tangent = [&](int r0, int c0, int r1, int c1) {
        const bool in0 = r0 >= 0 && r0 < s.height && c0 >= 0 && c0 < s.width && s.inside(r0, c0);
        const bool in1 = r1 >= 0 && r1 < s.height && c1 >= 0 && c1 < s.width && s.inside(r1, c1);
        const auto a = in0 ? s.point(r0, c0) : s.point(r, c), b = in1 ? s.point(r1, c1) : s.point(r, c);
        return std::array<double, 3>{b[0] - a[0], b[1] - a[1], b[2] - a[2]};
      };
      const auto tx = tangent(r, c - 1, r, c + 1), ty = tangent(r + 1, c, r - 1, c);  // right, up
      double n[3] = {tx[1] * ty[2] - tx[2] * ty[1], tx[2] * ty[0] - tx[0] * ty[2], tx[0] * ty[1] - tx[1] * ty[0]};
      const double nl = std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
      const double shade = nl > 0 ? std::max(0.0, (n[0] * light[0] + n[1] * light[1] + n[2] * light[2]) / nl) : 0.0;
      grey[at(s, r, c)] = static_cast<float>(0.08 + 0.92 * shade);
    }
  writePng8(path, grey.data(), s.width, s.height, 1);
}

MeshCounts writePlyMesh(const std::filesystem::path& path, const Surface& s, const std::vector<float>& normals,
                        const std::vector<float>& albedo) {
  const size_t plane = static_cast<size_t>(s.width) * s.height;
  if (normals.size() != 3 * plane || (!albedo.empty() && albedo.size() != plane))
    throw Error("writePlyMesh: normals or albedo do not match the surface for " + path.string());
  std::vector<int> vertex(plane, -1);
  MeshCounts k;
  for (size_t p = 0; p < plane; ++p)
    if (s.component[p] >= 0) vertex[p] = static_cast<int>(k.vertices++);
  std::vector<std::array<int, 3>> faces;
  for (int r = 0; r + 1 < s.height; ++r)
    for (int c = 0; c + 1 < s.width; ++c) {
      const int a = vertex[at(s, r, c)], b = vertex[at(s, r, c + 1)], cl = vertex[at(s, r + 1, c)], d = vertex[at(s, r + 1, c + 1)];
      if (a < 0 || b < 0 || cl < 0 || d < 0) continue;
      faces.push_back({a, cl, d});  // top-left, bottom-left, bottom-right: counter-clockwise from +z
      faces.push_back({a, d, b});
    }
  k.faces = faces.size();
  float white = 1;
  if (!albedo.empty()) {
    std::vector<float> v;
    for (size_t p = 0; p < plane; ++p)
      if (vertex[p] >= 0 && std::isfinite(albedo[p])) v.push_back(albedo[p]);
    if (!v.empty()) {
      const size_t q = std::min(v.size() - 1, static_cast<size_t>(0.99 * v.size()));
      std::nth_element(v.begin(), v.begin() + q, v.end());
      white = v[q] > 0 ? v[q] : 1;
    }
  }
  std::string out = "ply\nformat binary_little_endian 1.0\ncomment clps: integrated surface, camera coordinates "
                    "(x right, y up, z toward the camera)\nelement vertex " + std::to_string(k.vertices) +
                    "\nproperty float x\nproperty float y\nproperty float z\nproperty float nx\nproperty float ny\n"
                    "property float nz\n";
  if (!albedo.empty()) out += "property uchar red\nproperty uchar green\nproperty uchar blue\n";
  out += "element face " + std::to_string(k.faces) + "\nproperty list uchar int vertex_indices\nend_header\n";
  out.reserve(out.size() + k.vertices * 27 + k.faces * 13);
  for (int r = 0; r < s.height; ++r)
    for (int c = 0; c < s.width; ++c) {
      const size_t p = at(s, r, c);
      if (vertex[p] < 0) continue;
      for (const float v : s.point(r, c)) append(out, v);
      for (int i = 0; i < 3; ++i) append(out, normals[3 * p + i]);
      if (!albedo.empty()) {
        const float a = std::isfinite(albedo[p]) ? albedo[p] / white : 0.0f;
        const auto g = static_cast<uint8_t>(std::lround(255.0f * std::clamp(a, 0.0f, 1.0f)));
        for (int i = 0; i < 3; ++i) append(out, g);
      }
    }
  for (const auto& f : faces) {
    append(out, static_cast<uint8_t>(3));
    for (const int i : f) append(out, i);
  }
  writeFileAtomically(path, out);
  return k;
}

nlohmann::json writeSurfaceFiles(const std::filesystem::path& folder, const Surface& s, const IntegrationOptions& o,
                                 const std::vector<float>& normals, const std::vector<float>& albedo, bool withMesh) {
  nlohmann::json j;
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
  writeDepthNpy(folder / "depth.npy", s);
  const DepthPngScale k = writeDepthPng16(folder / "depth16.png", s);
  j["depth16_png"] = {{"scale", k.scale}, {"offset", k.offset}, {"formula", "z = offset + scale * value; value 0: outside"}};
  writeShadedDepthPng(folder / "depth_shaded.png", s);
  if (withMesh) {
    const MeshCounts m = writePlyMesh(folder / "mesh.ply", s, normals, albedo);
    j["mesh"] = {{"file", "mesh.ply"}, {"vertices", m.vertices}, {"faces", m.faces}, {"colours", !albedo.empty()}};
  }
  writeFileAtomically(folder / "depth.json", j.dump(2) + "\n");
  return j;
}

}  // namespace clps::ps
