#include "clps/render/mesh.hpp"

#include <assimp/postprocess.h>
#include <assimp/scene.h>

#include <algorithm>
#include <assimp/Importer.hpp>
#include <cctype>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <limits>
#include <unordered_map>
#include <utility>

#include "clps/runtime/error.hpp"
#include "clps/util/atomic_file.hpp"
#include "clps/util/paths.hpp"

namespace clps::render {
namespace fs = std::filesystem;

namespace {

// Geometry in double: the meshes are float, but products of float differences (areas, volumes,
// angles of slivers) lose too much in float.
struct D3 {
  double x = 0, y = 0, z = 0;
};
D3 d3(const Vec3& v) {
  return {v.x, v.y, v.z};
}
D3 operator-(const D3& a, const D3& b) {
  return {a.x - b.x, a.y - b.y, a.z - b.z};
}
D3 operator+(const D3& a, const D3& b) {
  return {a.x + b.x, a.y + b.y, a.z + b.z};
}
D3 operator*(const D3& a, double s) {
  return {a.x * s, a.y * s, a.z * s};
}
double dot(const D3& a, const D3& b) {
  return a.x * b.x + a.y * b.y + a.z * b.z;
}
D3 cross(const D3& a, const D3& b) {
  return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
}
double norm(const D3& a) {
  return std::sqrt(dot(a, a));
}
Vec3 toVec3(const D3& a) {
  return {static_cast<float>(a.x), static_cast<float>(a.y), static_cast<float>(a.z)};
}

// Twice the triangle's area times its unit normal (right-hand rule).
D3 areaVector(const TriangleMesh& m, size_t t) {
  const auto& f = m.triangles[t];
  const D3 a = d3(m.positions[f[0]]);
  return cross(d3(m.positions[f[1]]) - a, d3(m.positions[f[2]]) - a);
}

// Unit normal, or zero for a triangle without area.
D3 unitNormal(const TriangleMesh& m, size_t t) {
  const D3 n = areaVector(m, t);
  const double len = norm(n);
  return len > 0 ? n * (1 / len) : D3{};
}

bool finite(const Vec3& p) {
  return std::isfinite(p.x) && std::isfinite(p.y) && std::isfinite(p.z);
}

std::string formatPoint(const Vec3& p) {
  char buf[96];
  std::snprintf(buf, sizeof buf, "(%g, %g, %g)", static_cast<double>(p.x), static_cast<double>(p.y),
                static_cast<double>(p.z));
  return buf;
}

struct Box {
  D3 lo{std::numeric_limits<double>::infinity(), std::numeric_limits<double>::infinity(),
        std::numeric_limits<double>::infinity()};
  D3 hi{-lo.x, -lo.y, -lo.z};
  void add(const D3& p) {
    lo = {std::min(lo.x, p.x), std::min(lo.y, p.y), std::min(lo.z, p.z)};
    hi = {std::max(hi.x, p.x), std::max(hi.y, p.y), std::max(hi.z, p.z)};
  }
  D3 centre() const { return (lo + hi) * 0.5; }
  double diagonal() const { return lo.x <= hi.x ? norm(hi - lo) : 0; }
};

// An open component is turned by its signed volume (seen from its bounding-box centre) only when
// that volume is at least this fraction of the largest a surface of its area and extent can enclose
// (area x half-diagonal / 3: a sphere gives 1/sqrt(3)). A scan with holes (a bunny's base) has a
// clear inside and scores near a closed mesh's; a sheet or a strip scores near 0 and its side is
// arbitrary, so it is left as the propagation made it.
constexpr double kOpenVolumeFraction = 0.1;

const char* const kMeshExtensions[] = {".obj", ".ply", ".stl", ".off", ".dae", ".fbx", ".3ds", ".gltf", ".glb"};

}  // namespace

Vec3 TriangleMesh::faceNormal(size_t t) const {
  return toVec3(unitNormal(*this, t));
}

double TriangleMesh::area() const {
  double sum = 0;
  for (size_t t = 0; t < triangles.size(); ++t) sum += 0.5 * norm(areaVector(*this, t));
  return sum;
}

void orientFaces(TriangleMesh& mesh) {
  auto& tris = mesh.triangles;
  const size_t n = tris.size();
  if (n == 0) return;
  // Half-edge 3 t + k runs from corner k to corner k + 1 of triangle t (in the file's winding).
  // Sorting them by their undirected edge groups the faces around each edge.
  std::vector<std::pair<uint64_t, uint32_t>> edges;
  edges.reserve(3 * n);
  for (size_t t = 0; t < n; ++t)
    for (int k = 0; k < 3; ++k) {
      const uint32_t a = tris[t][k], b = tris[t][(k + 1) % 3];
      if (a == b) continue;  // a repeated index: no edge to cross
      edges.emplace_back((static_cast<uint64_t>(std::min(a, b)) << 32) | std::max(a, b),
                         static_cast<uint32_t>(3 * t + k));
    }
  std::sort(edges.begin(), edges.end());
  // The half-edge across a manifold edge (exactly two faces), else none: boundary and non-manifold
  // edges do not propagate orientation (and make their component open).
  constexpr uint32_t kNone = std::numeric_limits<uint32_t>::max();
  std::vector<uint32_t> across(3 * n, kNone);
  for (size_t i = 0; i < edges.size();) {
    size_t j = i;
    while (j < edges.size() && edges[j].first == edges[i].first) ++j;
    if (j - i == 2 && edges[i].second / 3 != edges[i + 1].second / 3) {
      across[edges[i].second] = edges[i + 1].second;
      across[edges[i + 1].second] = edges[i].second;
    }
    i = j;
  }
  auto start = [&](uint32_t h) { return tris[h / 3][h % 3]; };

  // Breadth-first over each component; flip[t]: t is to be reversed. Faces are reversed only at the
  // end so the half-edge numbering stays valid during the walk.
  std::vector<int32_t> component(n, -1);
  std::vector<char> flip(n, 0);
  std::vector<uint32_t> queue;
  int32_t components = 0;
  for (size_t seed = 0; seed < n; ++seed) {
    if (component[seed] >= 0) continue;
    const int32_t c = components++;
    component[seed] = c;
    queue.assign(1, static_cast<uint32_t>(seed));
    for (size_t q = 0; q < queue.size(); ++q) {
      const uint32_t f = queue[q];
      for (uint32_t k = 0; k < 3; ++k) {
        const uint32_t h = 3 * f + k, o = across[h];
        if (o == kNone) continue;
        const uint32_t g = o / 3;
        if (component[g] >= 0) continue;
        // In the file's windings both run the edge the same way when they start at the same vertex;
        // then g must be reversed unless f is.
        const bool sameWay = start(h) == start(o);
        flip[g] = static_cast<char>(sameWay != static_cast<bool>(flip[f]));
        component[g] = c;
        queue.push_back(g);
      }
    }
  }
  for (size_t t = 0; t < n; ++t)
    if (flip[t]) std::swap(tris[t][1], tris[t][2]);

  // Each component outward: by its signed volume relative to its bounding-box centre (exact for a
  // closed one, where the reference point does not matter).
  std::vector<Box> boxes(components);
  std::vector<char> closed(components, 1);
  for (size_t t = 0; t < n; ++t) {
    for (int k = 0; k < 3; ++k) {
      boxes[component[t]].add(d3(mesh.positions[tris[t][k]]));
      if (across[3 * t + k] == kNone) closed[component[t]] = 0;
    }
  }
  std::vector<double> volume(components, 0), area(components, 0);
  for (size_t t = 0; t < n; ++t) {
    const int32_t c = component[t];
    const D3 r = boxes[c].centre();
    const D3 a = d3(mesh.positions[tris[t][0]]) - r, b = d3(mesh.positions[tris[t][1]]) - r,
             d = d3(mesh.positions[tris[t][2]]) - r;
    volume[c] += dot(a, cross(b, d)) / 6;
    area[c] += 0.5 * norm(cross(b - a, d - a));
  }
  std::vector<char> reverse(components, 0);
  for (int32_t c = 0; c < components; ++c) {
    if (closed[c]) {
      reverse[c] = volume[c] < 0;
    } else {
      const double most = area[c] * 0.5 * boxes[c].diagonal() / 3;
      reverse[c] = volume[c] < 0 && -volume[c] >= kOpenVolumeFraction * most;
    }
  }
  for (size_t t = 0; t < n; ++t)
    if (reverse[component[t]]) std::swap(tris[t][1], tris[t][2]);
}

void computeCornerNormals(TriangleMesh& mesh, double creaseDegrees) {
  if (!std::isfinite(creaseDegrees)) throw clps::Error("computeCornerNormals: the crease angle is not a number");
  const auto& tris = mesh.triangles;
  const size_t n = tris.size(), nv = mesh.positions.size();
  std::vector<D3> normal(n);
  std::vector<char> valid(n);
  std::vector<double> angle(3 * n, 0);
  for (size_t t = 0; t < n; ++t) {
    normal[t] = unitNormal(mesh, t);
    valid[t] = norm(normal[t]) > 0;
    for (int k = 0; k < 3; ++k) {
      const D3 p = d3(mesh.positions[tris[t][k]]);
      const D3 u = d3(mesh.positions[tris[t][(k + 1) % 3]]) - p, v = d3(mesh.positions[tris[t][(k + 2) % 3]]) - p;
      angle[3 * t + k] = std::atan2(norm(cross(u, v)), dot(u, v));  // robust for slivers, unlike acos
    }
  }
  // The corners at each vertex (compressed rows).
  std::vector<uint32_t> first(nv + 1, 0), corners(3 * n);
  for (const auto& f : tris)
    for (uint32_t v : f) ++first[v + 1];
  for (size_t v = 0; v < nv; ++v) first[v + 1] += first[v];
  std::vector<uint32_t> fill(first.begin(), first.end() - 1);
  for (size_t t = 0; t < n; ++t)
    for (int k = 0; k < 3; ++k) corners[fill[tris[t][k]]++] = static_cast<uint32_t>(3 * t + k);

  // A small tolerance so that faces exactly at the crease angle (or coplanar at crease 0) count.
  const double cosCrease = std::cos(std::clamp(creaseDegrees, 0.0, 180.0) * M_PI / 180) - 1e-12;
  mesh.cornerNormals.assign(3 * n, Vec3{});
  for (size_t t = 0; t < n; ++t)
    for (int k = 0; k < 3; ++k) {
      const uint32_t v = tris[t][k];
      D3 sum;
      for (uint32_t i = first[v]; i < first[v + 1]; ++i) {
        const uint32_t f = corners[i] / 3;
        // A face without area has no direction of its own: its corners take every face around.
        if (!valid[f] || (valid[t] && dot(normal[f], normal[t]) < cosCrease)) continue;
        sum = sum + normal[f] * angle[corners[i]];
      }
      const double len = norm(sum);
      // Opposite faces cancelling (a fold) or nothing around: the face's own normal.
      D3 out = len > 1e-12 ? sum * (1 / len) : normal[t];
      if (norm(out) == 0) out = {0, 0, 1};  // a degenerate face alone at its vertices
      mesh.cornerNormals[3 * t + k] = toVec3(out);
    }
}

void prepareMesh(TriangleMesh& mesh, const MeshPreparation& prep, const std::string& what) {
  if (mesh.triangles.empty()) throw clps::Error(what + ": holds no triangles");
  const size_t nv = mesh.positions.size();
  Box box;
  for (size_t t = 0; t < mesh.triangles.size(); ++t)
    for (uint32_t v : mesh.triangles[t]) {
      if (v >= nv)
        throw clps::Error(what + ": triangle " + std::to_string(t) + " refers to vertex " + std::to_string(v) +
                          " of only " + std::to_string(nv));
      if (!finite(mesh.positions[v]))
        throw clps::Error(what + ": vertex " + std::to_string(v) + " has a non-finite coordinate " +
                          formatPoint(mesh.positions[v]));
      box.add(d3(mesh.positions[v]));
    }
  // Degenerate: repeated vertices, or an area negligible at the mesh's scale (no normal to speak of,
  // and the slivers of float rounding in a flat region).
  const double diag = box.diagonal(), minArea = 1e-12 * diag * diag;
  size_t kept = 0;
  for (size_t t = 0; t < mesh.triangles.size(); ++t) {
    const auto& f = mesh.triangles[t];
    if (f[0] == f[1] || f[1] == f[2] || f[0] == f[2]) continue;
    const double a = 0.5 * norm(areaVector(mesh, t));
    if (!(a > minArea) || a == 0) continue;
    mesh.triangles[kept++] = f;
  }
  if (kept == 0)
    throw clps::Error(what + ": every one of its " + std::to_string(mesh.triangles.size()) +
                      " triangles is degenerate (repeated vertices or no area)");
  mesh.triangles.resize(kept);

  // Unused vertices out, the others in their order.
  constexpr uint32_t kUnused = std::numeric_limits<uint32_t>::max();
  std::vector<uint32_t> index(nv, kUnused);
  for (const auto& f : mesh.triangles)
    for (uint32_t v : f) index[v] = 0;
  uint32_t next = 0;
  for (size_t v = 0; v < nv; ++v)
    if (index[v] != kUnused) {
      index[v] = next;
      mesh.positions[next++] = mesh.positions[v];
    }
  mesh.positions.resize(next);
  for (auto& f : mesh.triangles)
    for (auto& v : f) v = index[v];

  orientFaces(mesh);
  computeCornerNormals(mesh, prep.creaseDegrees);
}

namespace {

// Refuses a non-finite coordinate, numbering the vertices as assimp reads them (meshes in order;
// OBJ's are one per face corner, in face order), which is not necessarily the file's numbering.
void checkFinite(const aiScene& scene, const std::string& what) {
  size_t base = 0;
  for (unsigned i = 0; i < scene.mNumMeshes; ++i) {
    const aiMesh* m = scene.mMeshes[i];
    if (!m || !m->mVertices) continue;
    for (unsigned v = 0; v < m->mNumVertices; ++v) {
      const aiVector3D& p = m->mVertices[v];
      if (!finite({p.x, p.y, p.z}))
        throw clps::Error(what + ": vertex " + std::to_string(base + v) + " has a non-finite coordinate " +
                          formatPoint({p.x, p.y, p.z}));
    }
    base += m->mNumVertices;
  }
}

// The triangles of every mesh the scene's nodes place, in scene coordinates (node transforms
// applied). OBJ, PLY, STL and OFF give one root node with the identity, so for them this is the
// meshes as stored; COLLADA, FBX and glTF place (and may instance) meshes through their nodes.
void collectTriangles(const aiScene& scene, const std::string& what, std::vector<Vec3>& positions,
                      std::vector<std::array<uint32_t, 3>>& triangles) {
  auto addMesh = [&](const aiMesh& m, const aiMatrix4x4& transform) {
    if (!(m.mPrimitiveTypes & aiPrimitiveType_TRIANGLE) || !m.mVertices) return;  // points, lines
    const size_t base = positions.size();
    if (base + m.mNumVertices >= std::numeric_limits<uint32_t>::max())
      throw clps::Error(what + ": more vertices than 32-bit indices can number");
    for (unsigned v = 0; v < m.mNumVertices; ++v) {
      const aiVector3D p = transform * m.mVertices[v];
      const Vec3 q{p.x, p.y, p.z};
      if (!finite(q))  // the file's coordinates are finite (checkFinite): its node transform overflowed
        throw clps::Error(what + ": a vertex placed at a non-finite position " + formatPoint(q) +
                          " by its node transform");
      positions.push_back(q);
    }
    // A mirroring transform reverses the windings; undo that so the file's orientation survives.
    const bool mirrored = transform.Determinant() < 0;
    for (unsigned i = 0; i < m.mNumFaces; ++i) {
      const aiFace& f = m.mFaces[i];
      if (f.mNumIndices != 3) continue;  // a polygon assimp could not triangulate
      std::array<uint32_t, 3> tri{};
      for (int k = 0; k < 3; ++k) {
        if (f.mIndices[k] >= m.mNumVertices)
          throw clps::Error(what + ": a face refers to vertex " + std::to_string(f.mIndices[k]) + " of only " +
                            std::to_string(m.mNumVertices));
        tri[k] = static_cast<uint32_t>(base + f.mIndices[k]);
      }
      if (mirrored) std::swap(tri[1], tri[2]);
      triangles.push_back(tri);
    }
  };
  if (!scene.mRootNode) {
    for (unsigned i = 0; i < scene.mNumMeshes; ++i)
      if (scene.mMeshes[i]) addMesh(*scene.mMeshes[i], aiMatrix4x4());
    return;
  }
  // Depth first with an explicit stack: a file's hierarchy can be deeper than the call stack.
  std::vector<std::pair<const aiNode*, aiMatrix4x4>> stack{{scene.mRootNode, scene.mRootNode->mTransformation}};
  while (!stack.empty()) {
    const auto [node, transform] = stack.back();
    stack.pop_back();
    for (unsigned i = 0; i < node->mNumMeshes; ++i)
      if (node->mMeshes[i] < scene.mNumMeshes && scene.mMeshes[node->mMeshes[i]])
        addMesh(*scene.mMeshes[node->mMeshes[i]], transform);
    for (unsigned i = node->mNumChildren; i-- > 0;)
      if (node->mChildren[i]) stack.emplace_back(node->mChildren[i], transform * node->mChildren[i]->mTransformation);
  }
}

// Vertices at the same position become one. assimp keeps apart vertices whose normals or texture
// coordinates differ (a crease or a UV seam in the file); joined, the faces on either side are
// neighbours for orientation and smoothing, and creases come back from the crease angle.
void weldByPosition(std::vector<Vec3>& positions, std::vector<std::array<uint32_t, 3>>& triangles) {
  struct Key {
    uint32_t x, y, z;
    bool operator==(const Key& o) const { return x == o.x && y == o.y && z == o.z; }
  };
  struct Hash {
    size_t operator()(const Key& k) const { return static_cast<size_t>(hashSeed(k.x, k.y, k.z)); }
  };
  auto bits = [](float f) {
    f += 0.0f;  // -0 and +0 are the same place
    uint32_t u;
    std::memcpy(&u, &f, sizeof u);
    return u;
  };
  std::unordered_map<Key, uint32_t, Hash> seen;
  seen.reserve(positions.size());
  std::vector<uint32_t> index(positions.size());
  uint32_t next = 0;
  for (size_t v = 0; v < positions.size(); ++v) {
    const Vec3 p = positions[v];
    const auto [it, added] = seen.try_emplace(Key{bits(p.x), bits(p.y), bits(p.z)}, next);
    if (added) positions[next++] = p;
    index[v] = it->second;
  }
  positions.resize(next);
  for (auto& f : triangles)
    for (auto& v : f) v = index[v];
}

}  // namespace

TriangleMesh loadMesh(const fs::path& file, const MeshPreparation& prep) {
  const std::string what = file.string();
  if (const std::string why = paths::readProblem(file); !why.empty())
    throw clps::Error(what + ": cannot read the mesh (" + why + ")");
  if (!std::ifstream(file, std::ios::binary)) throw clps::Error(what + ": cannot read the mesh (unreadable)");
  std::error_code ec;
  if (fs::file_size(file, ec) == 0 && !ec) throw clps::Error(what + ": cannot read the mesh (an empty file)");

  // assimp logs only through its DefaultLogger, which is a NullLogger unless someone creates one:
  // nothing here creates one, so it prints nothing. Its own normals are not asked for (no
  // aiProcess_GenNormals / GenSmoothNormals): computeCornerNormals makes ours, with our creases.
  Assimp::Importer importer;
  auto failed = [&]() {
    std::string why = importer.GetErrorString();
    if (why.empty()) why = "assimp gave no reason";
    return clps::Error(what + ": cannot read the mesh (" + why + ")");
  };
  const aiScene* scene = nullptr;
  try {
    // Read as stored first: JoinIdenticalVertices merges a NaN vertex into some other vertex
    // (every comparison with it fails), so the coordinates are checked before it runs.
    scene = importer.ReadFile(what, 0);
    if (!scene) throw failed();
    checkFinite(*scene, what);
    // SortByPType splits meshes by primitive type; the point and line meshes it leaves are skipped
    // below (removing them here would make a file without triangles fail as "No meshes remaining").
    scene =
        importer.ApplyPostProcessing(aiProcess_Triangulate | aiProcess_JoinIdenticalVertices | aiProcess_SortByPType);
    if (!scene) throw failed();
  } catch (const clps::Error&) {
    throw;
  } catch (const std::exception& e) {  // assimp catches its import errors, not necessarily every other
    throw clps::Error(what + ": cannot read the mesh (" + e.what() + ")");
  }

  TriangleMesh mesh;
  mesh.name = file.stem().string();
  collectTriangles(*scene, what, mesh.positions, mesh.triangles);
  importer.FreeScene();
  if (mesh.triangles.empty()) throw clps::Error(what + ": holds no triangles");
  weldByPosition(mesh.positions, mesh.triangles);
  prepareMesh(mesh, prep, what);

  // Bounding-box centre to the origin, the farthest vertex to distance 1 (a uniform scale and a
  // shift: the corner normals stay as they are).
  Box box;
  for (const Vec3& p : mesh.positions) box.add(d3(p));
  const D3 c = box.centre();
  double radius = 0;
  for (const Vec3& p : mesh.positions) radius = std::max(radius, norm(d3(p) - c));
  if (!(radius > 0) || !std::isfinite(radius)) throw clps::Error(what + ": the mesh has no extent");
  for (Vec3& p : mesh.positions) p = toVec3((d3(p) - c) * (1 / radius));
  return mesh;
}

std::vector<fs::path> meshFilesIn(const fs::path& folderOrFile) {
  if (paths::isFolder(folderOrFile)) {
    std::vector<fs::path> files;
    for (const fs::path& p : paths::listFolder(folderOrFile)) {
      const std::string name = p.filename().string();
      if (name.empty() || name[0] == '.') continue;  // hidden files (editors', macOS's "._x.obj")
      std::string ext = p.extension().string();
      std::transform(ext.begin(), ext.end(), ext.begin(),
                     [](unsigned char ch) { return static_cast<char>(std::tolower(ch)); });
      if (std::find(std::begin(kMeshExtensions), std::end(kMeshExtensions), ext) == std::end(kMeshExtensions)) continue;
      if (!paths::readProblem(p).empty()) continue;  // a folder named x.obj, a FIFO
      files.push_back(p);
    }
    std::sort(files.begin(), files.end(),
              [](const fs::path& a, const fs::path& b) { return a.filename() < b.filename(); });
    if (files.empty()) {
      std::string list;
      for (const char* e : kMeshExtensions) list += std::string(list.empty() ? "" : " ") + e;
      throw clps::Error(folderOrFile.string() + ": holds no mesh files (" + list + ")");
    }
    return files;
  }
  if (const std::string why = paths::readProblem(folderOrFile); !why.empty())
    throw clps::Error(folderOrFile.string() + ": neither a mesh file nor a folder of them (" + why + ")");
  return {folderOrFile};
}

void writePly(const TriangleMesh& mesh, const fs::path& file) {
  const size_t n = mesh.triangles.size();
  if (mesh.cornerNormals.size() != 3 * n)
    throw clps::Error(file.string() + ": cannot write the mesh: " + std::to_string(mesh.cornerNormals.size()) +
                      " corner normals for " + std::to_string(n) + " triangles (prepareMesh computes them)");
  for (const auto& f : mesh.triangles)
    for (uint32_t v : f)
      if (v >= mesh.positions.size())
        throw clps::Error(file.string() + ": cannot write the mesh: a triangle refers to vertex " + std::to_string(v) +
                          " of only " + std::to_string(mesh.positions.size()));
  std::string name = mesh.name;
  for (char& ch : name)
    if (static_cast<unsigned char>(ch) < 0x20) ch = ' ';  // one header line
  std::string out = "ply\nformat ascii 1.0\ncomment clps mesh " + name + "\nelement vertex " + std::to_string(3 * n) +
                    "\nproperty float x\nproperty float y\nproperty float z\nproperty float nx\nproperty float ny\n"
                    "property float nz\nelement face " +
                    std::to_string(n) + "\nproperty list uchar int vertex_indices\nend_header\n";
  out.reserve(out.size() + n * 3 * 6 * 14 + n * 32);
  // Shortest round-trip text: reading the file back gives the same floats.
  auto put = [&out](float value, char after) {
    char buf[32];
    const auto r = std::to_chars(buf, buf + sizeof buf, value);
    out.append(buf, r.ptr);
    out.push_back(after);
  };
  for (size_t t = 0; t < n; ++t)
    for (int k = 0; k < 3; ++k) {
      const Vec3& p = mesh.positions[mesh.triangles[t][k]];
      const Vec3& q = mesh.cornerNormals[3 * t + k];
      put(p.x, ' '), put(p.y, ' '), put(p.z, ' '), put(q.x, ' '), put(q.y, ' '), put(q.z, '\n');
    }
  for (size_t t = 0; t < n; ++t)
    out += "3 " + std::to_string(3 * t) + ' ' + std::to_string(3 * t + 1) + ' ' + std::to_string(3 * t + 2) + '\n';
  writeFileAtomically(file, out);
}

}  // namespace clps::render
