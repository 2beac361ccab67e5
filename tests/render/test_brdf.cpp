// The Disney principled BRDF as the renderer evaluates it: reciprocity, energy conservation
// (white furnace: directional albedo <= 1 for every material the samplers draw, white base
// colour being the worst case), and the Lambertian limit.
#include <gtest/gtest.h>

#include <cmath>

#include "clps/render/brdf.hpp"
#include "clps/runtime/error.hpp"

using namespace clps::render;

namespace {

constexpr double kPi = 3.14159265358979323846;

Vec3 randomHemisphere(Rng& rng) {
  const double z = rng.uniform(0.02, 1.0), phi = rng.uniform(0, 2 * kPi), r = std::sqrt(1 - z * z);
  return Vec3{static_cast<float>(r * std::cos(phi)), static_cast<float>(r * std::sin(phi)), static_cast<float>(z)};
}

// GGX half-vector density D(h) (n.h) for alpha.
double ggxPdfH(double cosH, double a) {
  const double a2 = a * a, t = 1 + (a2 - 1) * cosH * cosH;
  return a2 / (kPi * t * t) * cosH;
}

// Directional albedo of a grey material for incidence l (n = z): integral of f(l, v) (n.v) over
// v, by one-sample multiple importance sampling over a mixture of cosine-weighted directions and
// GGX half-vector sampling at the specular and clearcoat roughness (narrow lobes included).
double albedo(const Material& m, const Vec3& l, int samples, Rng& rng) {
  const PreparedMaterial pm(m);
  const Vec3 n{0, 0, 1};
  const double alphas[2] = {std::max(0.0004, static_cast<double>(m.roughness) * m.roughness),
                            0.1 + (0.001 - 0.1) * m.clearcoatGloss};
  double sum = 0;
  for (int s = 0; s < samples; ++s) {
    const double pick = rng.uniform(), u1 = rng.uniform(), u2 = rng.uniform();
    Vec3 v;
    if (pick < 1.0 / 3) {
      const double r = std::sqrt(u1), phi = 2 * kPi * u2;
      v = Vec3{static_cast<float>(r * std::cos(phi)), static_cast<float>(r * std::sin(phi)),
               static_cast<float>(std::sqrt(std::max(0.0, 1 - u1)))};
    } else {
      const double a = alphas[pick < 2.0 / 3 ? 0 : 1];
      const double cosH = std::sqrt((1 - u1) / (1 + (a * a - 1) * u1)), sinH = std::sqrt(std::max(0.0, 1 - cosH * cosH));
      const Vec3 h{static_cast<float>(sinH * std::cos(2 * kPi * u2)), static_cast<float>(sinH * std::sin(2 * kPi * u2)),
                   static_cast<float>(cosH)};
      v = h * (2 * l.dot(h)) - l;
    }
    if (v.z <= 0) continue;
    v = v.normalized();
    const Vec3 h = (l + v).normalized();
    const double vh = std::max(1e-9f, v.dot(h));
    const double pdf = (v.z / kPi + ggxPdfH(h.z, alphas[0]) / (4 * vh) + ggxPdfH(h.z, alphas[1]) / (4 * vh)) / 3;
    float f[1];
    evaluateBrdf(pm, n, l, v, 1, f);
    sum += f[0] * v.z / pdf;
  }
  return sum / samples;
}

}  // namespace

TEST(Brdf, IsReciprocal) {
  Rng rng(7);
  for (auto family : {MaterialFamily::Diffuse, MaterialFamily::Specular, MaterialFamily::Metallic, MaterialFamily::Glossy}) {
    for (int i = 0; i < 200; ++i) {
      const Material m = sampleMaterial(family, rng, true);
      const PreparedMaterial pm(m);
      const Vec3 n = randomHemisphere(rng), a = randomHemisphere(rng), b = randomHemisphere(rng);
      float fab[3], fba[3];
      evaluateBrdf(pm, n, a, b, 3, fab);
      evaluateBrdf(pm, n, b, a, 3, fba);
      for (int c = 0; c < 3; ++c)
        ASSERT_NEAR(fab[c], fba[c], 1e-6 + 1e-4 * std::fabs(fab[c])) << familyName(family) << " " << m.describe();
    }
  }
}

TEST(Brdf, NeverReflectsMoreThanItReceives) {
  Rng rng(11);
  double worst = 0;
  std::string worstWhat;
  for (auto family : {MaterialFamily::Diffuse, MaterialFamily::Specular, MaterialFamily::Metallic, MaterialFamily::Glossy}) {
    for (int i = 0; i < 40; ++i) {
      Material m = sampleMaterial(family, rng, false);
      m.baseColor = {1, 1, 1};  // the most reflective base colour
      if (i == 0) m.specular = family == MaterialFamily::Specular ? 4.0f : 1.0f, m.sheen = 1;  // extremes
      if (i == 1) m.roughness = family == MaterialFamily::Metallic ? 0.3f : 0.02f;
      if (i == 2) m.roughness = family == MaterialFamily::Metallic ? 0.7f : 1.0f, m.sheen = 1, m.clearcoat = 1;
      for (double deg : {0.0, 30.0, 60.0, 75.0, 85.0}) {
        const double t = deg * kPi / 180;
        const Vec3 l{static_cast<float>(std::sin(t)), 0, static_cast<float>(std::cos(t))};
        double a = albedo(m, l, 20000, rng);
        if (a > 0.99) a = albedo(m, l, 400000, rng);  // close to the bound: a sharper estimate
        if (a > worst) worst = a, worstWhat = familyName(family) + " at " + std::to_string(deg) + " deg: " + m.describe();
      }
    }
  }
  // 400000 importance samples near the bound: the estimate is within about 0.3 % of the integral.
  EXPECT_LE(worst, 1.005) << worstWhat;
  EXPECT_GT(worst, 0.5) << "implausibly dark: " << worstWhat;
  std::cout << "largest directional albedo " << worst << " (" << worstWhat << ")\n";
}

TEST(Brdf, AlbedoEstimatorIsExactForLambertian) {
  // The furnace estimator itself: a white Lambertian surface reflects exactly what it receives.
  Material m;
  m.lambertian = true;
  m.baseColor = {1, 1, 1};
  Rng rng(5);
  EXPECT_NEAR(albedo(m, Vec3{0.5f, 0, 0.8660254f}, 20000, rng), 1.0, 0.01);
}

TEST(Brdf, LambertianIsBaseColourOverPi) {
  Material m;
  m.lambertian = true;
  m.baseColor = {0.2f, 0.5f, 0.9f};
  const PreparedMaterial pm(m);
  float f[3];
  evaluateBrdf(pm, Vec3{0, 0, 1}, Vec3{0.6f, 0, 0.8f}, Vec3{0, 0, 1}, 3, f);
  for (int c = 0; c < 3; ++c) EXPECT_FLOAT_EQ(f[c], m.baseColor[c] / static_cast<float>(kPi));
  evaluateBrdf(pm, Vec3{0, 0, 1}, Vec3{0.6f, 0, -0.8f}, Vec3{0, 0, 1}, 3, f);
  EXPECT_EQ(f[0], 0.0f) << "light below the surface";
}

TEST(Brdf, FamiliesFollowTheCyclesPsTable) {
  Rng rng(3);
  for (int i = 0; i < 500; ++i) {
    const Material d = sampleMaterial(MaterialFamily::Diffuse, rng, false);
    EXPECT_EQ(d.metallic, 0);
    EXPECT_LE(d.specular, 1);
    const Material s = sampleMaterial(MaterialFamily::Specular, rng, false);
    EXPECT_EQ(s.metallic, 0);
    EXPECT_LE(s.specular, 4);
    const Material m = sampleMaterial(MaterialFamily::Metallic, rng, false);
    EXPECT_EQ(m.metallic, 1);
    EXPECT_GE(m.roughness, 0.3f);
    EXPECT_LE(m.roughness, 0.7f);
    const Material g = sampleMaterial(MaterialFamily::Glossy, rng, true);
    EXPECT_LE(g.roughness, 0.2f);
    EXPECT_GE(g.roughness, 0.02f);
    EXPECT_EQ(d.baseColor[0], d.baseColor[2]) << "grey by default";
  }
  EXPECT_THROW(parseMaterialFamily("velvet"), clps::Error);
}
