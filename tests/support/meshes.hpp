// Small meshes the renderer's and tools' tests build or write themselves (the project's tests do
// not depend on ../shared/data/meshes).
#pragma once

#include <array>
#include <cmath>
#include <cstdint>
#include <map>
#include <utility>
#include <vector>

#include "clps/render/mesh.hpp"

namespace clps::testing {

// A unit sphere: an icosahedron subdivided `levels` times, every vertex on the sphere; the corner
// normals are the positions (the sphere's own normals).
inline render::TriangleMesh icosphere(int levels) {
  using render::Vec3;
  render::TriangleMesh m;
  m.name = "icosphere";
  const float t = (1 + std::sqrt(5.0f)) / 2;
  m.positions = {{-1, t, 0}, {1, t, 0}, {-1, -t, 0}, {1, -t, 0}, {0, -1, t}, {0, 1, t},
                 {0, -1, -t}, {0, 1, -t}, {t, 0, -1}, {t, 0, 1}, {-t, 0, -1}, {-t, 0, 1}};
  m.triangles = {{0, 11, 5}, {0, 5, 1}, {0, 1, 7}, {0, 7, 10}, {0, 10, 11}, {1, 5, 9}, {5, 11, 4},
                 {11, 10, 2}, {10, 7, 6}, {7, 1, 8}, {3, 9, 4}, {3, 4, 2}, {3, 2, 6}, {3, 6, 8},
                 {3, 8, 9}, {4, 9, 5}, {2, 4, 11}, {6, 2, 10}, {8, 6, 7}, {9, 8, 1}};
  for (Vec3& p : m.positions) p = p.normalized();
  for (int level = 0; level < levels; ++level) {
    std::map<std::pair<uint32_t, uint32_t>, uint32_t> middle;
    auto mid = [&](uint32_t a, uint32_t b) {
      const auto key = std::minmax(a, b);
      auto it = middle.find(key);
      if (it != middle.end()) return it->second;
      m.positions.push_back((m.positions[a] + m.positions[b]).normalized());
      return middle[key] = static_cast<uint32_t>(m.positions.size() - 1);
    };
    std::vector<std::array<uint32_t, 3>> next;
    for (const auto& f : m.triangles) {
      const uint32_t ab = mid(f[0], f[1]), bc = mid(f[1], f[2]), ca = mid(f[2], f[0]);
      next.push_back({f[0], ab, ca});
      next.push_back({f[1], bc, ab});
      next.push_back({f[2], ca, bc});
      next.push_back({ab, bc, ca});
    }
    m.triangles = std::move(next);
  }
  for (const auto& f : m.triangles)
    for (uint32_t v : f) m.cornerNormals.push_back(m.positions[v]);
  return m;
}

// A closed octahedron as OBJ text: the smallest closed mesh with a few distinct normals.
inline const char* octahedronObj() {
  return "v 1 0 0\nv -1 0 0\nv 0 1 0\nv 0 -1 0\nv 0 0 1\nv 0 0 -1\n"
         "f 1 3 5\nf 3 2 5\nf 2 4 5\nf 4 1 5\nf 3 1 6\nf 2 3 6\nf 4 2 6\nf 1 4 6\n";
}

}  // namespace clps::testing
