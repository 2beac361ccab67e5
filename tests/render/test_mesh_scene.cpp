// The path-traced mesh scenes: normals of a sphere mesh against the analytic ones, a cast shadow
// against its analytic boundary, the inter-reflections of a Lambertian V-groove against the
// groove's integral equation solved here independently, determinism across thread counts, the
// pooled scenes and their samples in the pipeline (same bytes whatever the threads, exact resume).
#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <memory>
#include <set>

#include "clps/render/mesh_samples.hpp"
#include "clps/render/mesh_scene.hpp"
#include "clps/render/pipeline.hpp"
#include "support/meshes.hpp"

using namespace clps::render;

namespace {

constexpr double kPi = 3.14159265358979323846;

// A unit sphere whose corner normals are the sphere's.
std::shared_ptr<TriangleMesh> icosphere(int levels) { return std::make_shared<TriangleMesh>(clps::testing::icosphere(levels)); }

// A rectangle [x0, x1] x [y0, y1] at height z, facing +z, as two triangles.
std::shared_ptr<TriangleMesh> quad(float x0, float x1, float y0, float y1, float z) {
  auto m = std::make_shared<TriangleMesh>();
  m->positions = {{x0, y0, z}, {x1, y0, z}, {x1, y1, z}, {x0, y1, z}};
  m->triangles = {{0, 1, 2}, {0, 2, 3}};
  m->cornerNormals.assign(6, Vec3{0, 0, 1});
  return m;
}

Material lambertian(float albedo) {
  Material m;
  m.lambertian = true;
  m.baseColor = {albedo, albedo, albedo};
  return m;
}

MeshScene::Surface surface(std::shared_ptr<TriangleMesh> mesh, const Material& m, Placement p = {}) {
  MeshScene::Surface s;
  s.mesh = std::move(mesh);
  s.placement = p;
  s.materials = SurfaceMaterials::uniform(m);
  return s;
}

}  // namespace

TEST(MeshScene, SphereNormalsMatchTheAnalyticOnes) {
  MeshScene scene;
  scene.width = scene.height = 48;
  const float radius = 20;
  scene.surfaces.push_back(surface(icosphere(4), lambertian(0.8f), {Rotation3{}, radius, Vec3{0, 0, 0}}));
  const MeshRender r = MeshSceneRenderer(scene).render({Vec3{0, 0, 1}}, PathTracing{0, 0, false}, 1);
  int inside = 0;
  double worst = 0;
  for (int row = 0; row < r.height; ++row)
    for (int col = 0; col < r.width; ++col) {
      const double x = col - (r.width - 1) / 2.0, y = (r.height - 1) / 2.0 - row, d2 = x * x + y * y;
      const bool analytic = d2 < radius * radius;
      if (d2 > (radius - 1.0) * (radius - 1.0) && d2 < (radius + 1.0) * (radius + 1.0)) continue;  // the outline's pixels
      ASSERT_EQ(r.mask[r.pixel(row, col)] != 0, analytic) << row << ", " << col;
      if (!analytic || d2 > (radius - 2.0) * (radius - 2.0)) continue;  // shading normals are bent at the outline
      const Vec3 n = r.normals[r.pixel(row, col)];
      const double z = std::sqrt(radius * radius - d2);
      const double cosine = (n.x * x + n.y * y + n.z * z) / radius;
      worst = std::max(worst, std::acos(std::min(1.0, cosine)) * 180 / kPi);
      // Direct light from the view direction on a white-ish Lambertian: albedo * n.z.
      EXPECT_NEAR(r.value(row, col, 0), 0.8 * n.z, 1e-5);
      ++inside;
    }
  EXPECT_GT(inside, 900);
  EXPECT_LT(worst, 0.5) << "worst angle between the mesh's shading normal and the sphere's, degrees";
}

TEST(MeshScene, CastShadowFollowsItsAnalyticBoundary) {
  // A sphere of radius 8 above a floor: a point p of the floor is in shadow when the ray p + t l
  // (t > 0) meets the sphere.
  MeshScene scene;
  scene.width = scene.height = 64;
  const float radius = 8;
  const Vec3 centre{-6, 4, 12};
  scene.surfaces.push_back(surface(icosphere(4), lambertian(0.5f), {Rotation3{}, radius, centre}));
  scene.surfaces.push_back(surface(quad(-40, 40, -40, 40, 0), lambertian(0.5f)));
  const Vec3 l = Vec3{0.6f, -0.3f, 0.75f}.normalized();
  const MeshRender r = MeshSceneRenderer(scene).render({l}, PathTracing{0, 0, false}, 1);
  int floorPixels = 0, shadowed = 0, disagree = 0;
  for (int row = 0; row < r.height; ++row)
    for (int col = 0; col < r.width; ++col) {
      const float x = col - (r.width - 1) / 2.0f, y = (r.height - 1) / 2.0f - row;
      if (std::fabs(r.depth[r.pixel(row, col)]) > 1e-3f) continue;  // the sphere
      const Vec3 p{x, y, 0}, d = centre - p;
      const float along = d.dot(l), miss2 = d.dot(d) - along * along;
      const bool analytic = along > 0 && miss2 < radius * radius;
      const bool rendered = r.value(row, col, 0) < 0.5f * 0.5f * l.z;
      // The miss distance changes by at most a pixel per pixel along the floor: a pixel whose miss
      // distance is within a pixel of the radius may be within a pixel of the outline, either way.
      const float boundary = std::fabs(std::sqrt(miss2) - radius);
      ++floorPixels;
      shadowed += analytic;
      if (analytic != rendered && boundary > 1.0f) ++disagree;
    }
  EXPECT_GT(floorPixels, 3000);
  EXPECT_GT(shadowed, 150);
  EXPECT_EQ(disagree, 0);
}

// A Lambertian V-groove along y: walls x = +-|s| sin(a), z = |s| cos(a) - h for s in [-w, w]... in
// the cross-section, each wall is a segment from the bottom (0, -h) to (+-w sin a, -h + w cos a),
// with a the half opening angle. With the light in the x-z plane, the radiance of a wall point is
// L(s) = L0(s) + rho * integral over the other wall of L(s') cos cos' / (2 r) ds' (the 2D view
// factor of infinitely long strips): solved here by quadrature, truncated at two bounces as the
// renderer's paths are.
TEST(MeshScene, VGrooveInterReflectionsMatchItsIntegralEquation) {
  const double a = 35 * kPi / 180, w = 24, rho = 0.8;
  const float len = 200;  // long against its width: the middle row sees an infinite groove
  const Vec3 l = Vec3{0.35f, 0, 0.94f}.normalized();
  auto groove = std::make_shared<TriangleMesh>();
  const float sx = static_cast<float>(w * std::sin(a)), sz = static_cast<float>(w * std::cos(a));
  groove->positions = {{0, -len, 0}, {0, len, 0}, {-sx, -len, sz}, {-sx, len, sz}, {sx, -len, sz}, {sx, len, sz}};
  groove->triangles = {{0, 1, 3}, {0, 3, 2}, {0, 4, 5}, {0, 5, 1}};
  const Vec3 nLeft = Vec3{static_cast<float>(std::cos(a)), 0, static_cast<float>(std::sin(a))};
  const Vec3 nRight = Vec3{static_cast<float>(-std::cos(a)), 0, static_cast<float>(std::sin(a))};
  groove->cornerNormals = {nLeft, nLeft, nLeft, nLeft, nLeft, nLeft, nRight, nRight, nRight, nRight, nRight, nRight};
  MeshScene scene;
  scene.width = 36, scene.height = 8;
  scene.surfaces.push_back(surface(groove, lambertian(static_cast<float>(rho))));
  PathTracing full{2, 2048, false};
  full.threads = 2;
  const MeshSceneRenderer renderer(scene);
  const MeshRender lit = renderer.render({l}, full, 7), direct = renderer.render({l}, PathTracing{0, 0, false}, 7);

  // The reference: N points per wall at their midpoints (u in (0, w) from the bottom).
  const int N = 600;
  const double du = w / N;
  auto position = [&](int wall, double u) {  // wall 0 left (x < 0), 1 right
    return std::array<double, 2>{(wall ? 1 : -1) * u * std::sin(a), u * std::cos(a)};
  };
  const std::array<double, 2> normal[2] = {{std::cos(a), std::sin(a)}, {-std::cos(a), std::sin(a)}};
  // Direct radiance with the cast shadow of the other wall (the light's ray from the point must
  // leave the groove above the other wall's rim).
  auto directAt = [&](int wall, double u) {
    const auto p = position(wall, u);
    const double cosL = normal[wall][0] * l.x + normal[wall][1] * l.z;
    if (cosL <= 0) return 0.0;
    const auto rim = position(1 - wall, w);
    // The ray p + t (lx, lz) crosses x = rim x at height z; shadowed when below the rim.
    if ((rim[0] - p[0]) * l.x > 0) {
      const double t = (rim[0] - p[0]) / l.x;
      if (p[1] + t * l.z < rim[1]) return 0.0;
    }
    return rho * cosL;
  };
  std::vector<double> L0(2 * N), L1(2 * N, 0), L2(2 * N, 0);
  for (int wall = 0; wall < 2; ++wall)
    for (int i = 0; i < N; ++i) L0[wall * N + i] = directAt(wall, (i + 0.5) * du);
  auto bounce = [&](const std::vector<double>& from, std::vector<double>& to) {
    for (int wall = 0; wall < 2; ++wall)
      for (int i = 0; i < N; ++i) {
        const auto p = position(wall, (i + 0.5) * du);
        double sum = 0;
        for (int j = 0; j < N; ++j) {
          const auto q = position(1 - wall, (j + 0.5) * du);
          const double dx = q[0] - p[0], dz = q[1] - p[1], r = std::sqrt(dx * dx + dz * dz);
          const double c1 = (normal[wall][0] * dx + normal[wall][1] * dz) / r;
          const double c2 = -(normal[1 - wall][0] * dx + normal[1 - wall][1] * dz) / r;
          if (c1 > 0 && c2 > 0) sum += from[(1 - wall) * N + j] * c1 * c2 / (2 * r) * du;
        }
        to[wall * N + i] = rho * sum;
      }
  };
  bounce(L0, L1);
  bounce(L1, L2);

  // Compare the middle rows' indirect light, pixel by pixel, away from the bottom and the rims.
  double sumRef = 0, sumAbs = 0;
  int compared = 0;
  for (int row = 3; row <= 4; ++row)
    for (int col = 0; col < scene.width; ++col) {
      const double x = col - (scene.width - 1) / 2.0;
      const int wall = x < 0 ? 0 : 1;
      const double u = std::fabs(x) / std::sin(a);
      if (u < 2 || u > w - 2) continue;
      const int i = std::clamp(static_cast<int>(u / du), 0, N - 1);
      const double ref = L1[wall * N + i] + L2[wall * N + i];
      const double got = lit.value(row, col, 0) - direct.value(row, col, 0);
      EXPECT_NEAR(direct.value(row, col, 0), L0[wall * N + i], 0.02 * rho) << "direct light, column " << col;
      sumRef += ref, sumAbs += std::fabs(got - ref), ++compared;
    }
  ASSERT_GT(compared, 30);
  const double relative = sumAbs / sumRef;
  std::cout << "V-groove: mean indirect " << sumRef / compared << ", mean absolute difference " << 100 * relative
            << " % of it over " << compared << " pixels\n";
  // The renderer's Monte-Carlo noise at 2,048 paths is about 1 % here; 4 % leaves room for it
  // and for the pixel's width against the quadrature's points.
  EXPECT_LT(relative, 0.04);

  // With the indirect filter (each wall is one plane: the 5 x 5 window's pixels on it are
  // averaged), 128 paths come as close as 2,048 without it.
  PathTracing filtered{2, 128, false};
  filtered.indirectFilterRadius = 2;
  const MeshRender f = renderer.render({l}, filtered, 7);
  double filteredAbs = 0;
  for (int row = 3; row <= 4; ++row)
    for (int col = 0; col < scene.width; ++col) {
      const double x = col - (scene.width - 1) / 2.0, u = std::fabs(x) / std::sin(a);
      if (u < 2 || u > w - 2) continue;
      const int wall = x < 0 ? 0 : 1, i = std::clamp(static_cast<int>(u / du), 0, N - 1);
      filteredAbs += std::fabs(f.value(row, col, 0) - direct.value(row, col, 0) - (L1[wall * N + i] + L2[wall * N + i]));
    }
  std::cout << "V-groove, 128 paths and the 5 x 5 filter: " << 100 * filteredAbs / sumRef << " %\n";
  EXPECT_LT(filteredAbs / sumRef, 0.04);
}

TEST(MeshScene, RenderingIsTheSameWhateverTheThreadCount) {
  MeshScene scene;
  scene.width = scene.height = 32;
  Material m;
  m.roughness = 0.3f, m.specular = 0.6f;
  scene.surfaces.push_back(surface(icosphere(2), m, {Rotation3{}, 10, Vec3{-3, 2, 4}}));
  scene.surfaces.push_back(surface(quad(-30, 30, -30, 30, -6), lambertian(0.6f)));
  const std::vector<Vec3> lights = {Vec3{0.3f, 0.2f, 0.93f}.normalized(), Vec3{-0.7f, 0.1f, 0.7f}.normalized()};
  PathTracing one{2, 8, true}, three{2, 8, true};
  three.threads = 3;
  const MeshSceneRenderer renderer(scene);
  const MeshRender a = renderer.render(lights, one, 5), b = renderer.render(lights, three, 5);
  EXPECT_EQ(a.values, b.values);
  EXPECT_EQ(a.mask, b.mask);
  const MeshRender c = renderer.render(lights, one, 6);
  EXPECT_NE(a.values, c.values) << "another seed draws other paths";
}

namespace {

std::shared_ptr<const MeshLibrary> smallLibrary() {
  auto lib = std::make_shared<MeshLibrary>();
  auto sphere = icosphere(2);
  sphere->name = "sphere";
  lib->meshes.push_back(sphere);
  lib->names.push_back("sphere");
  return lib;
}

PipelineConfig meshConfig() {
  PipelineConfig c;
  c.seed = 9;
  c.batchSize = 7;
  c.scenesPerBlock = 4;
  c.samplesPerScene = 3;
  c.maps.w = 16, c.maps.b = 3;
  c.scenes.gridSize = 32;
  c.scenes.minLights = 60, c.scenes.maxLights = 80;
  c.augmentation.maxLights = 50;
  c.meshes = smallLibrary();
  c.meshShare = 0.5;
  c.meshScenes.gridSize = 32;
  c.meshScenes.tracing.pathsPerPixel = 1;
  c.meshSamplesPerScene = 6;
  c.meshLanes = 3;
  return c;
}

}  // namespace

TEST(MeshScenes, SlotsCycleThroughStaggeredLanes) {
  // Every scene's samples are each used once, lanes change scenes at staggered samples.
  const int S = 6, P = 3;
  std::map<int64_t, std::set<int>> seen;
  for (int64_t g = 0; g < 200; ++g) {
    const MeshSampleSlot s = meshSampleSlot(g, S, P);
    EXPECT_EQ(s.scene % P, g % P);
    EXPECT_TRUE(seen[s.scene].insert(s.sample).second) << "mesh sample " << g << " repeats a scene's sample";
    EXPECT_LE(g, lastMeshSampleOf(s.scene, S, P));
  }
  for (int64_t scene = P; scene < 20; ++scene) EXPECT_EQ(seen[scene].size(), static_cast<size_t>(S)) << scene;
}

TEST(MeshScenes, PipelineBatchesAreIdenticalWhateverTheThreadsAndResumeExactly) {
  PipelineConfig one = meshConfig(), two = meshConfig();
  one.threads = 1, two.threads = 2;
  BatchPipeline a(one), b(two);
  std::vector<Batch> batches;
  for (int k = 0; k < 6; ++k) {
    const Batch x = a.next(), y = b.next();
    EXPECT_EQ(x.maps, y.maps) << "batch " << k;
    EXPECT_EQ(x.normals, y.normals) << "batch " << k;
    batches.push_back(x);
  }
  BatchPipeline resumed(meshConfig(), 4);
  const Batch r4 = resumed.next();
  EXPECT_EQ(r4.maps, batches[4].maps);
  EXPECT_EQ(r4.normals, batches[4].normals);
  // A mesh slot's sample is what sampleAt computes alone: sample 1 of block 0 is in slot 1, a mesh slot.
  std::vector<float> maps(meshConfig().maps.patchFloats()), normal(3);
  BatchPipeline::sampleAt(meshConfig(), 1, maps.data(), normal.data());
  EXPECT_EQ(std::vector<float>(batches[0].maps.begin() + static_cast<std::ptrdiff_t>(maps.size()),
                               batches[0].maps.begin() + static_cast<std::ptrdiff_t>(2 * maps.size())),
            maps);
  float norm = 0;
  for (float v : normal) norm += v * v;
  EXPECT_NEAR(norm, 1, 1e-4);
  EXPECT_GT(normal[2], 0) << "the target normal faces the camera";
}

TEST(MeshScenes, PooledScenesHoldEnoughCandidatesAndPlausibleValues) {
  const auto lib = smallLibrary();
  MeshSceneSampling s;
  s.gridSize = 32;
  s.tracing.pathsPerPixel = 1;
  for (uint64_t seed = 1; seed <= 4; ++seed) {
    const PooledMeshScene p = renderPooledScene(*lib, s, 50, 60, 2, seed);
    EXPECT_GE(p.candidates.size(), 16u) << "seed " << seed;
    EXPECT_GE(p.lights.size(), 50u);
    EXPECT_LE(p.lights.size(), 60u);
    double maxValue = 0;
    for (float v : p.render.values) {
      ASSERT_TRUE(std::isfinite(v));
      ASSERT_GE(v, 0);
      maxValue = std::max(maxValue, static_cast<double>(v));
    }
    EXPECT_GT(maxValue, 0.01) << "seed " << seed << ": the scene is lit";
  }
}
