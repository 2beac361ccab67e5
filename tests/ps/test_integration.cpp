// Normal integration on analytic surfaces (docs/integration.md): planes over masks with holes and
// several components on non-square images (exact), a sphere (orthographic and perspective), and a
// depth step whose height grows along its edge, which the bilateral method keeps sharp and the
// Poisson method smears. Errors are depth RMSE in pixels after removing each component's offset.
#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <iostream>

#include "clps/ps/integration.hpp"
#include "clps/runtime/error.hpp"

using namespace clps::ps;

namespace {

struct Analytic {
  int w = 0, h = 0;
  std::vector<float> normals;  // [H][W][3]
  std::vector<uint8_t> mask;
  std::vector<double> z;       // camera z (orthographic height, perspective -distance)
};

// An orthographic height field z(x, y) with gradient (zx, zy), x = col - (W-1)/2, y = (H-1)/2 - row.
Analytic heightField(int w, int h, const std::function<bool(double, double)>& inside,
                     const std::function<void(double, double, double&, double&, double&)>& f) {
  Analytic a;
  a.w = w, a.h = h;
  a.normals.assign(3 * w * h, 0.0f), a.mask.assign(w * h, 0), a.z.assign(w * h, 0);
  for (int r = 0; r < h; ++r)
    for (int c = 0; c < w; ++c) {
      const double x = c - 0.5 * (w - 1), y = 0.5 * (h - 1) - r;
      if (!inside(x, y)) continue;
      double z, zx, zy;
      f(x, y, z, zx, zy);
      const double len = std::sqrt(zx * zx + zy * zy + 1);
      const size_t p = static_cast<size_t>(r) * w + c;
      a.normals[3 * p] = static_cast<float>(-zx / len), a.normals[3 * p + 1] = static_cast<float>(-zy / len);
      a.normals[3 * p + 2] = static_cast<float>(1 / len);
      a.mask[p] = 1, a.z[p] = z;
    }
  return a;
}

// RMSE of s.z against the truth after removing each component's mean difference.
double rmseAfterOffsets(const Surface& s, const std::vector<double>& truth) {
  std::vector<double> sum(s.components, 0.0);
  std::vector<int> count(s.components, 0);
  for (size_t p = 0; p < truth.size(); ++p)
    if (s.component[p] >= 0) sum[s.component[p]] += s.z[p] - truth[p], ++count[s.component[p]];
  double se = 0;
  int n = 0;
  for (size_t p = 0; p < truth.size(); ++p)
    if (s.component[p] >= 0) {
      const double d = s.z[p] - truth[p] - sum[s.component[p]] / count[s.component[p]];
      se += d * d, ++n;
    }
  return std::sqrt(se / n);
}

Surface integrate(const Analytic& a, IntegrationMethod m, Camera camera = {}) {
  IntegrationOptions o;
  o.method = m;
  o.camera = camera;
  return integrateNormals(a.normals, a.mask, a.w, a.h, o);
}

}  // namespace

TEST(Integration, PlanesOverHolesAndSeveralComponentsAreExactWithOwnOffsets) {
  // Two discs, one with a hole, on a 71 x 40 image; each a plane of its own slope and height.
  auto inside = [](double x, double y) {
    const double r1 = std::hypot(x + 17, y), r2 = std::hypot(x - 18, y - 2);
    return (r1 < 15 && r1 > 4) || r2 < 12;
  };
  const Analytic a = heightField(71, 40, inside, [](double x, double y, double& z, double& zx, double& zy) {
    const bool left = x < 0;
    zx = left ? 0.3 : -0.7, zy = left ? -0.2 : 0.45;
    z = (left ? 10 : -30) + zx * x + zy * y;
  });
  for (const auto m : {IntegrationMethod::Poisson, IntegrationMethod::Bilateral}) {
    const Surface s = integrate(a, m);
    EXPECT_EQ(s.components, 2);
    const double e = rmseAfterOffsets(s, a.z);
    std::cout << integrationMethodName(m) << ": planes RMSE " << e << " px, " << s.iterations << " solves\n";
    EXPECT_LT(e, 1e-4);
    for (size_t p = 0; p < a.mask.size(); ++p) EXPECT_EQ(std::isnan(s.z[p]), !a.mask[p]);
  }
}

TEST(Integration, OrthographicSphereIsRecoveredToAFractionOfAPixel) {
  const double R = 24;
  const Analytic a = heightField(
      64, 57, [&](double x, double y) { return std::hypot(x, y) < R - 1.5; },
      [&](double x, double y, double& z, double& zx, double& zy) {
        z = std::sqrt(R * R - x * x - y * y), zx = -x / z, zy = -y / z;
      });
  for (const auto m : {IntegrationMethod::Poisson, IntegrationMethod::Bilateral}) {
    const Surface s = integrate(a, m);
    const double e = rmseAfterOffsets(s, a.z);
    std::cout << integrationMethodName(m) << ": sphere (R " << R << " px, depth range " << R << ") RMSE " << e << " px\n";
    EXPECT_LT(e, 0.25);
  }
}

TEST(Integration, PerspectiveSphereIsRecoveredUpToScale) {
  // A sphere of radius 1 at distance 5 on the axis, seen by a camera of focal 300 px.
  const int w = 160, h = 150;
  const double f = 300, cx = 0.5 * (w - 1) + 7, cy = 0.5 * (h - 1) - 4, D = 5, R = 1;
  Analytic a;
  a.w = w, a.h = h;
  a.normals.assign(3 * w * h, 0.0f), a.mask.assign(w * h, 0), a.z.assign(w * h, 0);
  for (int r = 0; r < h; ++r)
    for (int c = 0; c < w; ++c) {
      double d[3] = {c - cx, cy - r, -f};
      const double len = std::sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
      for (double& v : d) v /= len;
      // Ray t d against |p - (0, 0, -D)| = R.
      const double b = -D * d[2], disc = b * b - (D * D - R * R);
      if (disc <= 0) continue;
      const double t = b - std::sqrt(disc);
      const double p[3] = {t * d[0], t * d[1], t * d[2] + D};  // normal = p - centre
      if (p[2] < 0.3) continue;  // leave out the grazing rim
      const size_t i = static_cast<size_t>(r) * w + c;
      for (int k = 0; k < 3; ++k) a.normals[3 * i + k] = static_cast<float>(p[k]);
      a.mask[i] = 1, a.z[i] = t * d[2];
    }
  Camera cam;
  cam.focal = f, cam.cx = cx, cam.cy = cy;
  for (const auto m : {IntegrationMethod::Poisson, IntegrationMethod::Bilateral}) {
    const Surface s = integrate(a, m, cam);
    // Scale free: compare z / median z.
    std::vector<double> est, tru;
    for (size_t i = 0; i < a.z.size(); ++i)
      if (a.mask[i]) est.push_back(s.z[i]), tru.push_back(a.z[i]);
    double se = 0, scale = 0, norm = 0;
    for (size_t i = 0; i < est.size(); ++i) scale += est[i] * tru[i], norm += tru[i] * tru[i];
    scale /= norm;
    for (size_t i = 0; i < est.size(); ++i) se += std::pow(est[i] / scale - tru[i], 2);
    const double rel = std::sqrt(se / est.size()) / R;
    std::cout << integrationMethodName(m) << ": perspective sphere RMSE " << rel << " of the radius\n";
    EXPECT_LT(rel, 0.01);
    const auto top = s.point(h / 2, static_cast<int>(cx));
    EXPECT_LT(top[2], 0);  // in front of the camera
  }
}

TEST(Integration, BilateralKeepsAGrowingStepSharpWherePoissonSmearsIt) {
  // A board hinged along the middle row and lifted at the top (the upper right quadrant, z =
  // slope y), beside a flat floor: along the middle column a step that grows from 0 at the hinge
  // to slope * 31.5 px at the top. Its loop integrals (the curl of the normals' gradients) say so.
  const int w = 64, h = 64;
  const double slope = 1.0;
  const Analytic a = heightField(w, h, [](double, double) { return true; },
                                 [&](double x, double y, double& z, double& zx, double& zy) {
                                   const bool board = x > 0 && y > 0;
                                   zx = 0, zy = board ? slope : 0;
                                   z = board ? slope * y : 0;
                                 });
  const Surface poisson = integrate(a, IntegrationMethod::Poisson), bini = integrate(a, IntegrationMethod::Bilateral);
  const double ep = rmseAfterOffsets(poisson, a.z), eb = rmseAfterOffsets(bini, a.z);
  // The step in the top row: the largest difference between neighbours (a smeared step has none).
  auto jumpAtTop = [&](const Surface& s) {
    double m = 0;
    for (int c = 0; c + 1 < w; ++c) m = std::max(m, static_cast<double>(s.z[c + 1] - s.z[c]));
    return m;
  };
  const double trueJump = slope * 0.5 * (h - 1);
  std::cout << "step: poisson RMSE " << ep << " px (top jump " << jumpAtTop(poisson) << "), bilateral RMSE " << eb
            << " px (top jump " << jumpAtTop(bini) << ", " << bini.iterations << " solves); true top jump "
            << trueJump << "\n";
  // The bilateral energy is not convex: along the step, the pixel column whose centre is nearest
  // the edge joins the floor over part of its length (about 1.5 px RMSE over the image, 0.3 px
  // elsewhere); Poisson spreads the step over the whole board.
  EXPECT_GT(ep, 4.0);
  EXPECT_LT(eb, 0.4 * ep);
  EXPECT_NEAR(jumpAtTop(bini), trueJump, 2.0);
  EXPECT_LT(jumpAtTop(poisson), 0.5 * trueJump);
}

TEST(Integration, BadInputsThrow) {
  std::vector<float> n(3 * 6, 0.0f);
  std::vector<uint8_t> m(6, 1);
  EXPECT_THROW(integrateNormals(n, m, 3, 2), clps::Error);  // no normals: empty domain
  EXPECT_THROW(integrateNormals(n, m, 4, 2), clps::Error);  // sizes
  for (size_t p = 0; p < 6; ++p) n[3 * p + 2] = 1;
  IntegrationOptions o;
  o.camera.focal = -1;
  EXPECT_THROW(integrateNormals(n, m, 3, 2, o), clps::Error);
  EXPECT_THROW(parseIntegrationMethod("fft"), clps::Error);
  const Surface s = integrateNormals(n, m, 3, 2);
  for (const float z : s.z) EXPECT_NEAR(z, 0, 1e-6);
}
