// The mesh loader on small meshes the tests write themselves: orientation recovered from random
// flips (closed and open), shading normals against analytic ones and across creases, the same
// solid in STL and PLY, refusals that name the file, mesh folders, and the PLY writer read back.
// The shared training meshes ($CLPS_MESH_DIR or ../shared/data/meshes) are checked when present.
#include <gtest/gtest.h>
#include <sys/stat.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

#include "clps/render/mesh.hpp"
#include "clps/util/paths.hpp"
#include "support/errors.hpp"
#include "support/files.hpp"

using namespace clps::render;
using clps::testing::expectErrorContaining;
namespace fs = std::filesystem;

namespace {

// A fresh temporary folder, removed with everything in it when the test ends.
class TempDir {
 public:
  explicit TempDir(const std::string& what) : path_(clps::testing::freshTempDir("mesh-" + what)) {}
  ~TempDir() {
    std::error_code ec;
    fs::remove_all(path_, ec);
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  operator const fs::path&() const { return path_; }
  fs::path operator/(const fs::path& p) const { return path_ / p; }
  std::string string() const { return path_.string(); }

 private:
  fs::path path_;
};

fs::path writeText(const fs::path& p, const std::string& text) {
  std::ofstream(p, std::ios::binary) << text;
  return p;
}

// In double and by atan2: acos of a float dot product cannot tell directions 0.02 degrees apart.
double degreesBetween(const Vec3& a, const Vec3& b) {
  const double ax = a.x, ay = a.y, az = a.z, bx = b.x, by = b.y, bz = b.z;
  const double cx = ay * bz - az * by, cy = az * bx - ax * bz, cz = ax * by - ay * bx;
  return std::atan2(std::sqrt(cx * cx + cy * cy + cz * cz), ax * bx + ay * by + az * bz) * 180 / M_PI;
}

Vec3 centroid(const TriangleMesh& m, size_t t) {
  const auto& f = m.triangles[t];
  return (m.positions[f[0]] + m.positions[f[1]] + m.positions[f[2]]) * (1.0f / 3);
}

double signedVolume(const TriangleMesh& m) {
  double v = 0;
  for (const auto& f : m.triangles) v += m.positions[f[0]].dot(m.positions[f[1]].cross(m.positions[f[2]])) / 6.0;
  return v;
}

double boundingRadius(const TriangleMesh& m) {
  double r = 0;
  for (const Vec3& p : m.positions) r = std::max(r, static_cast<double>(p.norm()));
  return r;
}

// Edges whose two faces run them the same way (0 for a consistently oriented mesh); also counts
// the boundary edges (one face) and whether every edge has two faces.
struct EdgeCheck {
  size_t inconsistent = 0, boundary = 0, nonManifold = 0;
};
EdgeCheck checkEdges(const TriangleMesh& m) {
  std::map<std::pair<uint32_t, uint32_t>, std::vector<int>> edges;  // undirected edge -> +1 / -1 per face
  for (const auto& f : m.triangles)
    for (int k = 0; k < 3; ++k) {
      const uint32_t a = f[k], b = f[(k + 1) % 3];
      edges[{std::min(a, b), std::max(a, b)}].push_back(a < b ? 1 : -1);
    }
  EdgeCheck c;
  for (const auto& [e, dirs] : edges) {
    if (dirs.size() == 1) ++c.boundary;
    if (dirs.size() > 2) ++c.nonManifold;
    if (dirs.size() == 2 && dirs[0] == dirs[1]) ++c.inconsistent;
  }
  return c;
}

// A UV sphere of `radius` around `centre` as OBJ: triangle fans at the poles, quads between, each
// face written reversed with probability 1/2; without the faces whose ring is below `openRings`
// (a hole at the south pole) when that is positive.
fs::path writeUvSphere(const fs::path& p, int segments, int rings, double radius, Vec3 centre, uint64_t seed,
                       int openRings = 0) {
  std::ostringstream s;
  s.precision(9);
  s << "# UV sphere\n";
  auto vertex = [&](double theta, double phi) {
    s << "v " << centre.x + radius * std::sin(theta) * std::cos(phi) << ' '
      << centre.y + radius * std::sin(theta) * std::sin(phi) << ' ' << centre.z + radius * std::cos(theta) << '\n';
  };
  vertex(0, 0);  // 1: north pole
  for (int r = 1; r < rings; ++r)
    for (int k = 0; k < segments; ++k) vertex(M_PI * r / rings, 2 * M_PI * k / segments);
  vertex(M_PI, 0);  // south pole
  const int south = 2 + (rings - 1) * segments;
  auto ring = [&](int r, int k) { return 2 + (r - 1) * segments + (k % segments); };  // 1-based
  Rng rng(seed);
  auto face = [&](std::vector<int> f) {
    if (rng.chance(0.5)) std::reverse(f.begin(), f.end());
    s << 'f';
    for (int i : f) s << ' ' << i;
    s << '\n';
  };
  // Counter-clockwise seen from outside: north pole, then increasing theta and phi.
  for (int k = 0; k < segments; ++k) face({1, ring(1, k), ring(1, k + 1)});
  for (int r = 1; r + 1 < rings; ++r) {
    if (openRings > 0 && r + 1 >= rings - openRings) break;
    for (int k = 0; k < segments; ++k) face({ring(r, k), ring(r + 1, k), ring(r + 1, k + 1), ring(r, k + 1)});
  }
  if (openRings <= 0)
    for (int k = 0; k < segments; ++k) face({ring(rings - 1, k), south, ring(rings - 1, k + 1)});
  return writeText(p, s.str());
}

// The cube [-1, 1]^3 as 8 vertices and 12 triangles, outward, some reversed.
fs::path writeCube(const fs::path& p, uint64_t seed) {
  std::ostringstream s;
  for (int i = 0; i < 8; ++i)
    s << "v " << (i & 1 ? 1 : -1) << ' ' << (i & 2 ? 1 : -1) << ' ' << (i & 4 ? 1 : -1) << '\n';
  // Each side as the quad (a, b, c, d) counter-clockwise from outside (0-based vertex bits).
  const int sides[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4}, {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
  Rng rng(seed);
  for (const auto& q : sides)
    for (const auto& tri : {std::array<int, 3>{q[0], q[1], q[2]}, std::array<int, 3>{q[0], q[2], q[3]}}) {
      if (rng.chance(0.4))
        s << "f " << tri[0] + 1 << ' ' << tri[2] + 1 << ' ' << tri[1] + 1 << '\n';
      else
        s << "f " << tri[0] + 1 << ' ' << tri[1] + 1 << ' ' << tri[2] + 1 << '\n';
    }
  return writeText(p, s.str());
}

// An irregular tetrahedron, outward.
const Vec3 kTetra[4] = {{0, 0, 0}, {2, 0, 0}, {0, 1, 0}, {0.3f, 0.2f, 1.5f}};
const int kTetraFaces[4][3] = {{0, 2, 1}, {0, 1, 3}, {1, 2, 3}, {0, 3, 2}};

// b, a's PLY read back: the same corners in the same order, the same normals.
void compareRoundTrip(const TriangleMesh& a, const TriangleMesh& b) {
  ASSERT_EQ(b.triangleCount(), a.triangleCount());
  EXPECT_EQ(b.positions.size(), a.positions.size());  // the unshared corners welded again
  EXPECT_NEAR(b.area(), a.area(), 1e-5 * a.area());
  double worstPosition = 0, worstNormal = 0;
  for (size_t t = 0; t < a.triangleCount(); ++t)
    for (int k = 0; k < 3; ++k) {
      const Vec3 d = a.positions[a.triangles[t][k]] - b.positions[b.triangles[t][k]];
      worstPosition = std::max(worstPosition, static_cast<double>(d.norm()));
      worstNormal = std::max(worstNormal, degreesBetween(a.cornerNormals[3 * t + k], b.cornerNormals[3 * t + k]));
    }
  EXPECT_LT(worstPosition, 1e-6);
  EXPECT_LT(worstNormal, 1e-3);
}

}  // namespace

TEST(Mesh, SphereWithRandomFlipsAndQuadsLoadsOutwardWithAnalyticNormals) {
  const TempDir dir("sphere");
  const fs::path file = writeUvSphere(dir / "ball.obj", 96, 48, 3.7, {2, -1, 5}, 7);
  const TriangleMesh m = loadMesh(file);
  EXPECT_EQ(m.name, "ball");
  EXPECT_EQ(m.positions.size(), 2u + 47 * 96);
  EXPECT_EQ(m.triangleCount(), 2u * 96 + 2u * 46 * 96);  // the quads triangulated
  ASSERT_EQ(m.cornerNormals.size(), 3 * m.triangleCount());
  EXPECT_NEAR(boundingRadius(m), 1.0, 1e-6);
  const EdgeCheck edges = checkEdges(m);
  EXPECT_EQ(edges.inconsistent, 0u);
  EXPECT_EQ(edges.boundary, 0u);
  size_t inward = 0;
  double worst = 0;
  for (size_t t = 0; t < m.triangleCount(); ++t) {
    if (m.faceNormal(t).dot(centroid(m, t)) <= 0) ++inward;
    for (int k = 0; k < 3; ++k)
      worst = std::max(worst, degreesBetween(m.cornerNormals[3 * t + k], m.positions[m.triangles[t][k]]));
  }
  EXPECT_EQ(inward, 0u);
  EXPECT_LT(worst, 1.0) << "degrees";
  EXPECT_GT(signedVolume(m), 0);
  EXPECT_NEAR(m.area(), 4 * M_PI, 0.01 * 4 * M_PI);
}

TEST(Mesh, CubeKeepsItsCreasesSharpAndAveragesAboveTheCreaseAngle) {
  const TempDir dir("cube");
  const fs::path file = writeCube(dir / "cube.obj", 3);
  const TriangleMesh sharp = loadMesh(file);  // crease 40 degrees
  ASSERT_EQ(sharp.positions.size(), 8u);
  ASSERT_EQ(sharp.triangleCount(), 12u);
  EXPECT_NEAR(boundingRadius(sharp), 1.0, 1e-6);
  EXPECT_GT(signedVolume(sharp), 0);
  for (size_t t = 0; t < 12; ++t) {
    EXPECT_GT(sharp.faceNormal(t).dot(centroid(sharp, t)), 0) << t;
    for (int k = 0; k < 3; ++k) EXPECT_LT(degreesBetween(sharp.cornerNormals[3 * t + k], sharp.faceNormal(t)), 1e-3);
  }
  MeshPreparation wide;
  wide.creaseDegrees = 100;
  const TriangleMesh smooth = loadMesh(file, wide);
  // Angle-weighted, every side counts 90 degrees at a corner however it is triangulated, so the
  // mean is the diagonal exactly.
  for (size_t t = 0; t < 12; ++t)
    for (int k = 0; k < 3; ++k)
      EXPECT_LT(degreesBetween(smooth.cornerNormals[3 * t + k], smooth.positions[smooth.triangles[t][k]]), 1e-3);
}

TEST(Mesh, StlAndPlyOfOneTetrahedronLoadAlike) {
  const TempDir dir("tetra");
  std::ostringstream stl, ply;
  stl << "solid tetra\n";
  for (const auto& f : kTetraFaces) {
    stl << " facet normal 0 0 0\n  outer loop\n";
    for (int i : f) stl << "   vertex " << kTetra[i].x << ' ' << kTetra[i].y << ' ' << kTetra[i].z << '\n';
    stl << "  endloop\n endfacet\n";
  }
  stl << "endsolid tetra\n";
  writeText(dir / "tetra.stl", stl.str());
  // Binary STL: 80-byte header, count, per facet a normal, three vertices and a 2-byte attribute.
  std::string bin(80, ' ');
  const uint32_t count = 4;
  bin.append(reinterpret_cast<const char*>(&count), 4);
  for (const auto& f : kTetraFaces) {
    const float zero[3] = {0, 0, 0};
    bin.append(reinterpret_cast<const char*>(zero), 12);
    for (int i : f) {
      const float v[3] = {kTetra[i].x, kTetra[i].y, kTetra[i].z};
      bin.append(reinterpret_cast<const char*>(v), 12);
    }
    bin.append(2, '\0');
  }
  writeText(dir / "tetra_binary.stl", bin);
  ply << "ply\nformat ascii 1.0\nelement vertex 4\nproperty float x\nproperty float y\nproperty float z\n"
         "element face 4\nproperty list uchar int vertex_indices\nend_header\n";
  for (const Vec3& v : kTetra) ply << v.x << ' ' << v.y << ' ' << v.z << '\n';
  for (const auto& f : kTetraFaces) ply << "3 " << f[0] << ' ' << f[1] << ' ' << f[2] << '\n';
  writeText(dir / "tetra.ply", ply.str());

  const TriangleMesh a = loadMesh(dir / "tetra.stl"), b = loadMesh(dir / "tetra_binary.stl"),
                     c = loadMesh(dir / "tetra.ply");
  for (const TriangleMesh* m : {&a, &b, &c}) {
    EXPECT_EQ(m->positions.size(), 4u) << m->name;  // the STL's per-facet corners welded
    EXPECT_EQ(m->triangleCount(), 4u) << m->name;
    EXPECT_NEAR(m->area(), a.area(), 1e-6) << m->name;
    EXPECT_GT(signedVolume(*m), 0) << m->name;
    EXPECT_EQ(checkEdges(*m).inconsistent, 0u) << m->name;
  }
}

TEST(Mesh, BadFilesAreRefusedNamingThem) {
  const TempDir dir("bad");
  auto refused = [](const fs::path& p, const std::vector<std::string>& what) {
    std::vector<std::string> fragments{p.string()};
    fragments.insert(fragments.end(), what.begin(), what.end());
    expectErrorContaining([&] { loadMesh(p); }, fragments);
  };
  testing::internal::CaptureStdout();
  testing::internal::CaptureStderr();
  refused(dir / "missing.obj", {"missing"});
  fs::create_directories(dir / "folder.obj");
  refused(dir / "folder.obj", {"a folder"});
  ASSERT_EQ(mkfifo((dir / "pipe.obj").c_str(), 0600), 0);
  refused(dir / "pipe.obj", {"a FIFO"});  // refused without opening it (which would block)
  refused(writeText(dir / "empty.obj", ""), {"empty"});
  refused(writeText(dir / "points.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\n"), {});
  refused(writeText(dir / "lines.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nl 1 2\nl 2 3\n"), {});
  refused(writeText(dir / "nan.obj", "v 0 0 0\nv 1 0 0\nv 0 nan 0\nv 0 0 1\nf 1 2 3\nf 1 2 4\n"), {"non-finite"});
  refused(writeText(dir / "repeated.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 1 2\nf 2 3 3\n"), {"degenerate"});
  refused(writeText(dir / "collinear.obj", "v 0 0 0\nv 1 0 0\nv 2 0 0\nv 3 0 0\nf 1 2 3\nf 1 2 4\nf 2 4 3\n"),
          {"degenerate"});
  std::string garbage(4096, '\0');
  Rng rng(11);
  for (char& ch : garbage) ch = static_cast<char>(rng.next() & 0xff);
  refused(writeText(dir / "garbage.bin", garbage), {});
  refused(writeText(dir / "garbage.stl", garbage), {});
  refused(writeText(dir / "garbage.ply", garbage), {});
  const std::string out = testing::internal::GetCapturedStdout(), err = testing::internal::GetCapturedStderr();
  EXPECT_EQ(out, "") << "assimp must not print";
  EXPECT_EQ(err, "") << "assimp must not print";
}

TEST(Mesh, NoFacesAndOnlyLinesSayNoTriangles) {
  const TempDir dir("notri");
  const fs::path points = writeText(dir / "points.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\n");
  const fs::path lines = writeText(dir / "lines.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nl 1 2\nl 2 3\n");
  for (const fs::path& p : {points, lines}) expectErrorContaining([&] { loadMesh(p); }, {p.string(), "no triangles"});
}

TEST(Mesh, OpenStripIsOrientedConsistentlyAfterRandomFlips) {
  const TempDir dir("strip");
  // A strip of 40 quads, bent into a quarter circle, each quad two triangles, half reversed.
  std::ostringstream s;
  const int n = 40;
  for (int i = 0; i <= n; ++i) {
    const double a = 0.5 * M_PI * i / n;
    s << "v " << std::cos(a) << ' ' << std::sin(a) << " 0\nv " << std::cos(a) << ' ' << std::sin(a) << " 0.3\n";
  }
  Rng rng(5);
  for (int i = 0; i < n; ++i) {
    const int a = 2 * i + 1, b = a + 1, c = a + 2, d = a + 3;
    for (const auto& tri : {std::array<int, 3>{a, c, d}, std::array<int, 3>{a, d, b}}) {
      if (rng.chance(0.5))
        s << "f " << tri[0] << ' ' << tri[2] << ' ' << tri[1] << '\n';
      else
        s << "f " << tri[0] << ' ' << tri[1] << ' ' << tri[2] << '\n';
    }
  }
  const TriangleMesh m = loadMesh(writeText(dir / "strip.obj", s.str()));
  ASSERT_EQ(m.triangleCount(), 2u * n);
  const EdgeCheck e = checkEdges(m);
  EXPECT_EQ(e.inconsistent, 0u);
  EXPECT_EQ(e.boundary, 2u * n + 2);
  // One side throughout: the normals turn through 90 degrees only, so each is within 45 degrees
  // of their mean when all are on the same side.
  Vec3 mean;
  for (size_t t = 0; t < m.triangleCount(); ++t) mean = mean + m.faceNormal(t);
  for (size_t t = 0; t < m.triangleCount(); ++t) EXPECT_GT(m.faceNormal(t).dot(mean), 0) << t;
  // Smooth along the bend (2.25 degrees between neighbouring quads): inside the strip the corner
  // normals are not the faces'.
  double most = 0;
  for (size_t t = 0; t < m.triangleCount(); ++t)
    for (int k = 0; k < 3; ++k) most = std::max(most, degreesBetween(m.cornerNormals[3 * t + k], m.faceNormal(t)));
  EXPECT_GT(most, 0.5);
  EXPECT_LT(most, 2.5);
}

TEST(Mesh, OpenSphereWithAHoleTurnsOutward) {
  // A scan-like open surface: the sphere without its southern cap still has a clear inside.
  const TempDir dir("open");
  for (uint64_t seed : {1, 2, 3}) {
    const TriangleMesh m = loadMesh(writeUvSphere(dir / "holed.obj", 32, 16, 1.0, {0, 0, 0}, seed, 4));
    EXPECT_GT(checkEdges(m).boundary, 0u);
    EXPECT_EQ(checkEdges(m).inconsistent, 0u);
    // Centred on its bounding box, not the sphere's centre: judge by the sphere's centre instead,
    // which lies on the z axis inside the shell.
    double outward = 0;
    for (size_t t = 0; t < m.triangleCount(); ++t) {
      const Vec3 c = centroid(m, t), nrm = m.faceNormal(t);
      outward += nrm.x * c.x + nrm.y * c.y > 0 ? 1 : -1;
    }
    EXPECT_EQ(outward, static_cast<double>(m.triangleCount())) << "seed " << seed;
  }
}

TEST(Mesh, PrepareDropsDegenerateTrianglesAndUnusedVerticesAndNamesWhat) {
  TriangleMesh m;
  m.name = "test";
  m.positions = {{9, 9, 9}, {0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {2, 0, 0}};
  m.triangles = {{1, 2, 3}, {1, 1, 2}, {1, 2, 4}};  // a good one, repeated indices, collinear
  prepareMesh(m, {}, "the test mesh");
  ASSERT_EQ(m.triangleCount(), 1u);
  ASSERT_EQ(m.positions.size(), 3u);  // the unused (9, 9, 9) and (2, 0, 0) gone
  EXPECT_EQ(m.positions[0].x, 0);
  EXPECT_NEAR(m.area(), 0.5, 1e-9);
  ASSERT_EQ(m.cornerNormals.size(), 3u);
  for (const Vec3& n : m.cornerNormals) EXPECT_LT(degreesBetween(n, m.faceNormal(0)), 1e-4);

  TriangleMesh bad;
  bad.positions = {{0, 0, 0}, {1, 0, 0}};
  bad.triangles = {{0, 1, 1}};
  expectErrorContaining([&] { prepareMesh(bad, {}, "mesh X"); }, {"mesh X", "degenerate"});
  bad.triangles.clear();
  expectErrorContaining([&] { prepareMesh(bad, {}, "mesh Y"); }, {"mesh Y", "no triangles"});
  bad.triangles = {{0, 1, 7}};
  expectErrorContaining([&] { prepareMesh(bad, {}, "mesh Z"); }, {"mesh Z", "vertex 7"});
}

TEST(Mesh, SeparateNormalsInTheFileDoNotSplitTheSurface) {
  // Each side of the cube with its own "vn" (as exporters write flat-shaded solids): assimp keeps
  // the corners apart; welded by position, it is one closed solid again.
  const TempDir dir("vn");
  std::ostringstream s;
  for (int i = 0; i < 8; ++i)
    s << "v " << (i & 1 ? 1 : -1) << ' ' << (i & 2 ? 1 : -1) << ' ' << (i & 4 ? 1 : -1) << '\n';
  s << "vn 0 0 -1\nvn 0 0 1\nvn 0 -1 0\nvn 0 1 0\nvn -1 0 0\nvn 1 0 0\n";
  const int sides[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4}, {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
  for (int k = 0; k < 6; ++k) {
    // Sides 2 and 5 reversed: only propagation across the welded edges can fix them.
    s << 'f';
    for (int i = 0; i < 4; ++i) s << ' ' << sides[k][k == 2 || k == 5 ? 3 - i : i] + 1 << "//" << k + 1;
    s << '\n';
  }
  const TriangleMesh m = loadMesh(writeText(dir / "cube_vn.obj", s.str()));
  EXPECT_EQ(m.positions.size(), 8u);
  EXPECT_EQ(m.triangleCount(), 12u);
  const EdgeCheck e = checkEdges(m);
  EXPECT_EQ(e.boundary, 0u);
  EXPECT_EQ(e.inconsistent, 0u);
  for (size_t t = 0; t < m.triangleCount(); ++t) EXPECT_GT(m.faceNormal(t).dot(centroid(m, t)), 0) << t;
}

TEST(Mesh, FilesOfAFolderByExtensionSortedByName) {
  const TempDir dir("folder");
  for (const char* name :
       {"README", "README.md", "notes.txt", "b.OBJ", "a.ply", "c.Stl", "d.GLB", "e.off", ".hidden.obj"})
    writeText(dir / name, "x");
  fs::create_directories(dir / "sub.obj");
  const std::vector<fs::path> files = meshFilesIn(dir);
  std::vector<std::string> names;
  for (const auto& f : files) names.push_back(f.filename().string());
  EXPECT_EQ(names, (std::vector<std::string>{"a.ply", "b.OBJ", "c.Stl", "d.GLB", "e.off"}));
  EXPECT_EQ(meshFilesIn(dir / "a.ply"), std::vector<fs::path>{dir / "a.ply"});

  const TempDir none("folder-none");
  writeText(none / "README.md", "no meshes here");
  expectErrorContaining([&] { meshFilesIn(none); }, {none.string(), "no mesh files"});
  expectErrorContaining([&] { meshFilesIn(none / "gone"); }, {(none / "gone").string(), "missing"});
}

TEST(Mesh, WrittenPlyLoadsBackAsTheSameMesh) {
  const TempDir dir("ply");
  // Smooth and creased: no two faces near the crease angle (40 degrees), which rounding could tip.
  for (const fs::path& source :
       {writeUvSphere(dir / "ball.obj", 24, 12, 2.0, {1, 2, 3}, 9), writeCube(dir / "cube.obj", 4)}) {
    SCOPED_TRACE(source.string());
    const TriangleMesh a = loadMesh(source);
    const fs::path ply = fs::path(source).replace_extension(".ply");
    writePly(a, ply);
    const std::string text = clps::testing::readFile(ply);
    EXPECT_EQ(text.rfind("ply\nformat ascii 1.0\n", 0), 0u);
    EXPECT_NE(text.find("element vertex " + std::to_string(3 * a.triangleCount()) + "\n"), std::string::npos);
    EXPECT_NE(text.find("element face " + std::to_string(a.triangleCount()) + "\n"), std::string::npos);
    EXPECT_NE(text.find("property float nz\n"), std::string::npos);
    compareRoundTrip(a, loadMesh(ply));
  }
  // Nothing but the sources and the PLYs: no temporary left behind.
  EXPECT_EQ(clps::paths::listFolder(dir),
            (std::vector<fs::path>{dir / "ball.obj", dir / "ball.ply", dir / "cube.obj", dir / "cube.ply"}));
}

// The shared training meshes, when present: each loads, unit radius, consistently oriented,
// closed ones outward, shading normals close to their faces.
TEST(MeshData, SharedMeshesLoadCleanly) {
  const char* env = std::getenv("CLPS_MESH_DIR");
  const fs::path dir = env && *env ? fs::path(env) : fs::path(CLPS_SOURCE_DIR) / ".." / "shared" / "data" / "meshes";
  if (!clps::paths::isFolder(dir)) GTEST_SKIP() << "no mesh folder at " << dir << " (set CLPS_MESH_DIR)";
  const std::vector<fs::path> files = meshFilesIn(dir);
  for (const fs::path& f : files) {
    SCOPED_TRACE(f.string());
    const TriangleMesh m = loadMesh(f);
    EXPECT_GT(m.triangleCount(), 100u);
    EXPECT_NEAR(boundingRadius(m), 1.0, 1e-5);
    const EdgeCheck e = checkEdges(m);
    EXPECT_LT(e.inconsistent, m.triangleCount() / 1000 + 1);
    if (e.boundary == 0 && e.nonManifold == 0) {
      EXPECT_GT(signedVolume(m), 0);
    }
    size_t agree = 0;
    for (size_t t = 0; t < m.triangleCount(); ++t)
      for (int k = 0; k < 3; ++k) agree += degreesBetween(m.cornerNormals[3 * t + k], m.faceNormal(t)) <= 40.5;
    EXPECT_EQ(agree, 3 * m.triangleCount());
  }
}
