// Normal integration on the renderer's height fields with their known depth (SurfaceGrid::depth):
// the test-suite shapes (sphere, turtle, bowl), a ball half sunk into a slope (an occluding
// boundary whose jump grows from 0 where the slope meets the ball), and the least-squares normals
// of a rendered Lambertian turtle. Depth RMSE in pixels after removing each component's offset.
#include <gtest/gtest.h>

#include <cmath>
#include <iostream>

#include "clps/ps/classical.hpp"
#include "clps/ps/integration.hpp"
#include "clps/render/scene_io.hpp"

using namespace clps;
using namespace clps::render;

namespace {

std::vector<float> gridNormals(const SurfaceGrid& g) {
  std::vector<float> n(3 * g.normal.size());
  for (size_t p = 0; p < g.normal.size(); ++p) n[3 * p] = g.normal[p].x, n[3 * p + 1] = g.normal[p].y, n[3 * p + 2] = g.normal[p].z;
  return n;
}

double rmseAfterOffsets(const ps::Surface& s, const SurfaceGrid& g) {
  std::vector<double> sum(s.components, 0.0);
  std::vector<int> count(s.components, 0);
  for (size_t p = 0; p < g.depth.size(); ++p)
    if (s.component[p] >= 0) sum[s.component[p]] += s.z[p] - g.depth[p], ++count[s.component[p]];
  double se = 0;
  int n = 0;
  for (size_t p = 0; p < g.depth.size(); ++p)
    if (s.component[p] >= 0) se += std::pow(s.z[p] - g.depth[p] - sum[s.component[p]] / count[s.component[p]], 2), ++n;
  return std::sqrt(se / n);
}

// Both methods on the grid's exact normals (or `normals`); returns {poisson, bilateral} RMSE.
std::array<double, 2> integrateBoth(const std::string& name, const SurfaceGrid& g, const std::vector<float>& normals) {
  std::array<double, 2> e{};
  for (const auto m : {ps::IntegrationMethod::Poisson, ps::IntegrationMethod::Bilateral}) {
    ps::IntegrationOptions o;
    o.method = m;
    const ps::Surface s = ps::integrateNormals(normals, g.mask, g.width, g.height, o);
    e[m == ps::IntegrationMethod::Bilateral] = rmseAfterOffsets(s, g);
    std::cout << name << " (" << g.width << " x " << g.height << ", depth range " << g.maxDepth - g.minDepth << " px, "
              << s.components << " component(s)): " << ps::integrationMethodName(m) << " RMSE "
              << e[m == ps::IntegrationMethod::Bilateral] << " px, " << s.seconds << " s\n";
  }
  return e;
}

}  // namespace

TEST(IntegrationRendered, SuiteShapesAreRecoveredFromTheirNormals) {
  for (const auto& [shape, name] : {std::pair{SuiteShape::Sphere, "sphere"}, std::pair{SuiteShape::Turtle, "turtle"},
                                   std::pair{SuiteShape::Bowl, "bowl"}}) {
    const SurfaceGrid g = rasterise(suiteShape(shape, 128), 128, 128, 0, false);
    const auto e = integrateBoth(name, g, gridNormals(g));
    // The sphere is smooth up to its steep rim. The turtle's legs and head pass under its shell
    // (jumps of a few pixels that the normals cannot tell: both methods join them). The bowl's
    // lip drops steeply outside: the bilateral method keeps that slope, Poisson flattens it.
    if (shape == SuiteShape::Sphere) { EXPECT_LT(std::max(e[0], e[1]), 0.6); }
    if (shape == SuiteShape::Turtle) { EXPECT_LT(std::max(e[0], e[1]), 2.5); }
    if (shape == SuiteShape::Bowl) { EXPECT_LT(e[1], std::min(1.0, 0.5 * e[0])); }
  }
}

TEST(IntegrationRendered, BilateralKeepsTheOcclusionOfABallSunkIntoASlope) {
  SceneDescription scene;
  Shape slope;
  slope.kind = ShapeKind::Plane, slope.cz = -4, slope.gx = 0.6f, slope.gy = 0.15f;
  Shape ball;
  ball.kind = ShapeKind::Ellipsoid, ball.a = ball.b = ball.c = 30;
  scene.shapes = {slope, ball};
  const SurfaceGrid g = rasterise(scene, 120, 100, 0, false);
  const auto e = integrateBoth("ball in a slope", g, gridNormals(g));
  EXPECT_LT(e[1], 0.35 * e[0]);
  EXPECT_LT(e[1], 2.0);
}

TEST(IntegrationRendered, LeastSquaresNormalsOfARenderedTurtleIntegrateToItsShape) {
  SceneRequest q;
  q.geometry = suiteShape(SuiteShape::Turtle, 128);
  Material m;
  m.lambertian = true, m.baseColor = {0.7f, 0.7f, 0.7f};
  for (auto& s : q.geometry.shapes) s.material.materials = {m}, s.material.sites = {{0, 0}};
  q.width = q.height = 128;
  q.lights = uniformCap(24, 45, 0.3);
  q.render.interreflections = false;
  const RenderedScene r = renderScene(q);
  const auto data = toPhotometricData(r.scene);
  const auto e = integrateBoth("turtle, least-squares normals (Lambertian, 24 lights, cast shadows)", r.grid,
                               ps::solveLeastSquares(data));
  EXPECT_LT(e[0], 3.0);
  EXPECT_LT(e[1], 3.0);
}
