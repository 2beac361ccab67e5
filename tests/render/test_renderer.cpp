// The renderer against analytic answers: exact normals, the shadow of a sphere on a plane,
// a Lambertian scene written to disk and recovered by least squares, quarter-turn equivariance
// (rotating the lights by 90 degrees = rotating the images), determinism.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <unistd.h>

#include "clps/ps/classical.hpp"
#include "clps/ps/dataset_io.hpp"
#include "clps/ps/evaluation.hpp"
#include "clps/render/scene_io.hpp"
#include "support/files.hpp"

using namespace clps::render;
namespace fs = std::filesystem;

namespace {

fs::path tempDir(const std::string& what) { return clps::testing::freshTempDir("render-" + what, false); }

Vec3 fromAngles(double elevationDeg, double azimuthDeg) {
  const double e = elevationDeg * M_PI / 180, a = azimuthDeg * M_PI / 180;
  return Vec3{static_cast<float>(std::cos(e) * std::cos(a)), static_cast<float>(std::cos(e) * std::sin(a)),
              static_cast<float>(std::sin(e))};
}

}  // namespace

TEST(Geometry, AnalyticGradientsMatchFiniteDifferences) {
  Rng rng(21);
  SceneSampling sampling;
  int checked = 0;
  for (int s = 0; s < 40; ++s) {
    SceneDescription scene = sampleScene(rng, 64, sampling);
    for (auto& shape : scene.shapes)  // steps and creases have no derivative at their line
      shape.details.erase(std::remove_if(shape.details.begin(), shape.details.end(),
                                         [](const Detail& d) { return d.kind == DetailKind::Step || d.kind == DetailKind::Crease; }),
                          shape.details.end());
    for (int k = 0; k < 50; ++k) {
      const float x = static_cast<float>(rng.uniform(-30, 30)), y = static_cast<float>(rng.uniform(-30, 30));
      for (const auto& shape : scene.shapes) {
        float z, zx, zy, z1, z2, g1, g2;
        const float h = 1e-2f;
        if (!evaluateShape(shape, x, y, z, zx, zy) || !evaluateShape(shape, x + h, y, z1, g1, g2) ||
            !evaluateShape(shape, x - h, y, z2, g1, g2))
          continue;
        if (std::fabs(zx) > 5) continue;  // near an outline the slope is steep and float FD meaningless
        const double fd = (static_cast<double>(z1) - z2) / (2 * h);
        EXPECT_NEAR(zx, fd, 2e-2 + 2e-2 * std::fabs(fd)) << "shape kind " << static_cast<int>(shape.kind);
        ++checked;
      }
    }
  }
  EXPECT_GT(checked, 500);
}

TEST(Geometry, SphereNormalsAreExact) {
  const SceneDescription scene = suiteShape(SuiteShape::Sphere, 65);
  const SurfaceGrid g = rasterise(scene, 65, 65);
  const float radius = 0.42f * 65;
  double worst = 0;
  for (int r = 0; r < 65; ++r)
    for (int c = 0; c < 65; ++c) {
      const float x = g.worldX(static_cast<float>(c)), y = g.worldY(static_cast<float>(r));
      const bool inside = x * x + y * y < radius * radius * (1 - 1e-4f);
      if (std::fabs(x * x + y * y - radius * radius) < 1) continue;  // on the outline
      ASSERT_EQ(g.mask[g.index(r, c)] != 0, inside) << r << "," << c;
      if (!inside) continue;
      const Vec3 expect = Vec3{x, y, std::sqrt(radius * radius - x * x - y * y)}.normalized();
      worst = std::max(worst, std::acos(std::min(1.0f, expect.dot(g.normal[g.index(r, c)]))) * 180 / M_PI);
    }
  EXPECT_LT(worst, 0.05) << "degrees";
  // Image rows grow toward -y: the top row of the sphere faces up (+y).
  EXPECT_GT(g.normal[g.index(10, 32)].y, 0.5f);
  EXPECT_GT(g.normal[g.index(32, 55)].x, 0.5f);
}

// A hemisphere of radius R resting on the plane z = 0 (a height field has no overhangs, so a
// floating ball would be a ball on a column): a plane point P is in its shadow iff the ray
// P + t l (t > 0) passes within R of the centre.
TEST(Shadows, SphereOnAPlaneMatchesTheAnalyticBoundary) {
  const int n = 96;
  const float radius = 18, height = 0;
  SceneDescription scene;
  Shape plane;
  plane.kind = ShapeKind::Plane;
  scene.shapes.push_back(plane);
  Shape ball;
  ball.kind = ShapeKind::Ellipsoid;
  ball.cx = -4, ball.cy = 3, ball.cz = height, ball.a = ball.b = ball.c = radius;
  scene.shapes.push_back(ball);
  const SurfaceGrid g = rasterise(scene, n, n);
  for (const Vec3 l : {fromAngles(30, -30), fromAngles(20, 200), fromAngles(45, 90)}) {
    RenderOptions options;
    options.interreflections = false;
    const SceneRenderer renderer(g, {l}, options, 1);
    int shadowed = 0, mismatches = 0, far = 0;
    for (int r = 0; r < n; ++r)
      for (int c = 0; c < n; ++c) {
        const size_t i = g.index(r, c);
        if (g.depth[i] > 0.5f) continue;  // the sphere itself
        const Vec3 p{g.worldX(static_cast<float>(c)), g.worldY(static_cast<float>(r)), 0};
        const Vec3 toCentre = Vec3{ball.cx, ball.cy, ball.cz} - p;
        const float t = toCentre.dot(l);
        const float miss = (toCentre - l * t).norm() - radius;  // < 0: the ray enters the sphere
        const bool expected = t > 0 && miss < 0;
        const bool got = renderer.castShadow(r, c, 0);
        shadowed += expected;
        if (got != expected) {
          ++mismatches;
          // The height field is sampled per pixel: allow disagreement within a pixel of the boundary.
          if (std::fabs(miss) > 1.0f) ++far;
        }
      }
    EXPECT_GT(shadowed, 200) << "the test needs a shadow on the plane";
    EXPECT_EQ(far, 0) << "pixels more than a pixel from the analytic boundary disagree";
    EXPECT_LT(mismatches, shadowed / 10);
  }
}

TEST(Shadows, AStepShadowsTheLowerSideByItsHeightOverTheTangentOfTheElevation) {
  // A wall of height 10 at x = -0.5 (z = 10 on the left, 0 on the right); a light from the
  // left (-x) at elevation e shades a strip of length 10 / tan(e) on the right.
  const int n = 80;
  SceneDescription scene;
  Shape plane;
  plane.kind = ShapeKind::Plane;
  Detail step;
  step.kind = DetailKind::Step;
  step.nx = -1, step.ny = 0, step.offset = 0.5f, step.amp = 10;  // +10 where -x - 0.5 > 0
  plane.details.push_back(step);
  scene.shapes.push_back(plane);
  const SurfaceGrid g = rasterise(scene, n, n);
  const double elevation = 30;
  const Vec3 l = fromAngles(elevation, 180);  // the light is toward -x
  const SceneRenderer renderer(g, {l}, RenderOptions{}, 1);
  const int row = n / 2;
  int edge = -1;
  for (int c = 0; c < n; ++c)
    if (g.depth[g.index(row, c)] < 5) {
      edge = c;
      break;
    }
  ASSERT_GE(edge, 0);
  int length = 0;
  while (edge + length < n && renderer.castShadow(row, edge + length, 0)) ++length;
  // The wall is at x = -0.5: the shadow covers x in (-0.5, -0.5 + 10 / tan 30) = 17.3 px.
  const double expected = 10 / std::tan(elevation * M_PI / 180);
  const double start = g.worldX(static_cast<float>(edge));
  EXPECT_NEAR(start + length - 1, -0.5 + expected, 1.5) << "shadow from x = " << start << ", " << length << " px";
}

TEST(Renderer, AttachedShadowsAreBlack) {
  const SurfaceGrid g = rasterise(suiteShape(SuiteShape::Sphere, 48), 48, 48);
  const Vec3 l = fromAngles(20, 0);
  SceneRenderer renderer(g, {l}, RenderOptions{}, 1);
  RenderOptions noIndirect;
  noIndirect.interreflections = false;
  SceneRenderer direct(g, {l}, noIndirect, 1);
  int checked = 0;
  for (int r = 0; r < 48; ++r)
    for (int c = 0; c < 48; ++c) {
      const size_t i = g.index(r, c);
      if (!g.mask[i] || g.subIndex[i] >= 0 || g.normal[i].dot(l) > -0.05f) continue;
      const int j = 0;
      float v;
      direct.shadePixel(r, c, &j, 1, &v);
      EXPECT_EQ(v, 0.0f);
      ++checked;
    }
  EXPECT_GT(checked, 100);
}

// Lambertian, no shadows (gentle slopes, lights within 35 degrees), no noise, 16-bit, through
// the DiLiGenT writer and clps::ps's loader and least-squares solver.
TEST(Renderer, LambertianSceneIsRecoveredByLeastSquares) {
  SceneRequest q;
  q.width = 72, q.height = 64;
  Shape terrain;
  terrain.kind = ShapeKind::Plane;
  terrain.gx = 0.1f, terrain.gy = -0.05f;
  Detail waves;
  waves.kind = DetailKind::Waves;
  waves.waves = {{0.2f, 0.05f, 0.3f, 1.2f}, {-0.07f, 0.15f, 1.0f, 1.5f}, {0.3f, -0.3f, 2.0f, 0.4f}};
  terrain.details.push_back(waves);
  Rng rng(3);
  SceneSampling lambert;
  lambert.family = MaterialFamily::Lambertian;
  terrain.material = sampleMaterialField(rng, 0, 0, 40, lambert);
  q.geometry.shapes.push_back(terrain);
  q.lights = uniformCap(40, 35, 0.2);
  q.minIntensity = 0.6, q.maxIntensity = 1.4;
  q.render.castShadows = false;
  q.render.interreflections = false;
  q.sensor.bits = 16;
  q.exposureQuantile = 1.0, q.exposureLevel = 0.95;  // nothing saturates
  const RenderedScene r = renderScene(q);
  for (size_t p = 0; p < r.grid.normal.size(); ++p)
    for (const Vec3& l : q.lights) ASSERT_GT(r.grid.normal[p].dot(l), 0.05f) << "the test scene must be shadow-free";
  const fs::path dir = tempDir("lambert");
  clps::ps::writeDiligentFolder(dir, r.scene);
  clps::ps::LoadOptions lo;
  lo.progress = false;
  const auto data = clps::ps::loadFolder(dir, lo);
  ASSERT_EQ(data.numLights(), 40);
  ASSERT_TRUE(data.hasNormals());
  const auto normals = clps::ps::solveLeastSquares(data);
  const auto stats = clps::ps::errorStats(clps::ps::angularErrorMap(normals, data.normals, data.mask));
  EXPECT_EQ(stats.pixels, static_cast<size_t>(72 * 64));
  EXPECT_LT(stats.mean, 0.1) << clps::ps::humanLine("lambertian", stats);
  std::cout << clps::ps::humanLine("lambertian 16-bit", stats) << "\n";
  fs::remove_all(dir);
}

// Rendering commutes with quarter turns about the view axis: the scene rotated by 90 degrees
// under lights rotated by 90 degrees gives the images rotated by 90 degrees. Shadows,
// inter-reflections and edge sub-samples on.
TEST(Renderer, RotatingTheLightsByAQuarterTurnRotatesTheImages) {
  const int n = 48;
  Rng rng(5);
  SceneSampling sampling;
  for (int s = 0; s < 4; ++s) {
    const SceneDescription scene = sampleScene(rng, n, sampling);
    LightSet lights;
    lights.directions = uniformHemisphere(24, rng.uniform(0, 6.28), 2, rng);
    lights.intensities.assign(24, {1, 1, 1});
    for (int quarter = 1; quarter <= 3; ++quarter) {
      const double c = quarter == 2 ? -1 : 0, sn = quarter == 1 ? 1 : quarter == 3 ? -1 : 0;
      LightSet turned = lights;
      for (auto& d : turned.directions)
        d = Vec3{static_cast<float>(c * d.x - sn * d.y), static_cast<float>(sn * d.x + c * d.y), d.z};
      const SurfaceGrid g0 = rasterise(scene, n, n, 0), g1 = rasterise(scene, n, n, 90.0 * quarter);
      const RenderedImages a = renderAll(g0, lights, RenderOptions{}, 1, 0.01f, 1);
      const RenderedImages b = renderAll(g1, turned, RenderOptions{}, 1, 0.01f, 1);
      size_t mismatches = 0, total = 0;
      double worst = 0;
      for (size_t j = 0; j < lights.size(); ++j)
        for (int r = 0; r < n; ++r)
          for (int col = 0; col < n; ++col) {
            // View position p = (x, y) of the turned image shows the scene point Rz(-t) p.
            const float x = g1.worldX(static_cast<float>(col)), y = g1.worldY(static_cast<float>(r));
            const float sx = static_cast<float>(c * x + sn * y), sy = static_cast<float>(-sn * x + c * y);
            const int sc = static_cast<int>(std::lround(sx + 0.5f * (n - 1))), sr = static_cast<int>(std::lround(0.5f * (n - 1) - sy));
            const float va = a.values[(j * n + sr) * n + sc], vb = b.values[(j * n + r) * n + col];
            ++total;
            const double d = std::fabs(va - vb);
            if (d > 1e-4 + 1e-3 * std::fabs(va)) ++mismatches, worst = std::max(worst, d);
          }
      // Float rounding can flip a shadow ray that grazes the surface exactly: a handful of values.
      EXPECT_LE(mismatches, total / 1000) << "scene " << s << " quarter " << quarter << ": worst " << worst;
    }
  }
}

TEST(Renderer, SameSeedSameImagesOtherSeedOtherImages) {
  auto make = [](uint64_t seed, int threads) {
    SceneRequest q;
    q.width = q.height = 40;
    Rng rng(seed);
    q.geometry = sampleScene(rng, 40, SceneSampling{});
    q.lights = uniformHemisphere(12, 0.3, 2, rng);
    q.minIntensity = 0.5, q.maxIntensity = 1.5;
    q.sensor.fullWell = 5000, q.sensor.readNoise = 1e-3;
    q.calibrationDegrees = 1;
    q.seed = seed;
    q.threads = threads;
    return renderScene(q).scene;
  };
  const auto a = make(9, 1), b = make(9, 2), c = make(10, 2);
  EXPECT_EQ(a.images, b.images) << "independent of the thread count";
  EXPECT_EQ(a.directions, b.directions);
  EXPECT_NE(a.images, c.images);
}

TEST(Renderer, WrittenLightsCarryTheCalibrationError) {
  SceneRequest q;
  q.width = q.height = 16;
  q.geometry = suiteShape(SuiteShape::Sphere, 16);
  Rng rng(1);
  q.lights = uniformHemisphere(200, 0, 0, rng);
  q.calibrationDegrees = 1.0;
  const auto r = renderScene(q);
  double sum = 0;
  for (size_t j = 0; j < q.lights.size(); ++j) {
    const Vec3 w{r.scene.directions[3 * j], r.scene.directions[3 * j + 1], r.scene.directions[3 * j + 2]};
    sum += std::acos(std::min(1.0f, w.dot(q.lights[j]))) * 180 / M_PI;
  }
  const double mean = sum / q.lights.size();  // Rayleigh mean: sigma sqrt(pi / 2) = 1.25 degrees
  EXPECT_GT(mean, 0.9);
  EXPECT_LT(mean, 1.6);
}
