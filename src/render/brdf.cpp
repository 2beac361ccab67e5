#include "clps/render/brdf.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "clps/runtime/error.hpp"

namespace clps::render {
namespace {

constexpr float kPi = 3.14159265358979f;
constexpr float kMinRoughness = 0.02f;

inline float schlickWeight(float c) {
  const float m = std::clamp(1.0f - c, 0.0f, 1.0f);
  const float m2 = m * m;
  return m2 * m2 * m;
}
inline float mixf(float a, float b, float t) { return a + (b - a) * t; }
// GTR2 (GGX) normal distribution.
inline float ggx(float nDotH, float a) {
  const float a2 = a * a, t = 1 + (a2 - 1) * nDotH * nDotH;
  return a2 / (kPi * t * t);
}
// GTR1 (Berry), clearcoat.
inline float gtr1(float nDotH, float a) {
  if (a >= 1) return 1 / kPi;
  const float a2 = a * a, t = 1 + (a2 - 1) * nDotH * nDotH;
  return (a2 - 1) / (kPi * std::log(a2) * t);
}
// Smith GGX masking for one direction divided by 2 n.d (Burley's smithG_GGX): G1 / (2 n.d).
inline float smithOverCos(float nDotD, float a) {
  const float a2 = a * a, c2 = nDotD * nDotD;
  return 1 / (nDotD + std::sqrt(a2 + c2 - a2 * c2));
}

}  // namespace

Material Material::lerp(const Material& a, const Material& b, float t) {
  Material m;
  for (int c = 0; c < 3; ++c) m.baseColor[c] = mixf(a.baseColor[c], b.baseColor[c], t);
  m.metallic = mixf(a.metallic, b.metallic, t);
  m.specular = mixf(a.specular, b.specular, t);
  m.specularTint = mixf(a.specularTint, b.specularTint, t);
  m.roughness = mixf(a.roughness, b.roughness, t);
  m.sheen = mixf(a.sheen, b.sheen, t);
  m.sheenTint = mixf(a.sheenTint, b.sheenTint, t);
  m.clearcoat = mixf(a.clearcoat, b.clearcoat, t);
  m.clearcoatGloss = mixf(a.clearcoatGloss, b.clearcoatGloss, t);
  m.lambertian = t < 0.5f ? a.lambertian : b.lambertian;
  return m;
}

std::array<float, 3> Material::diffuseAlbedo() const {
  std::array<float, 3> a{};
  for (int c = 0; c < 3; ++c) a[c] = lambertian ? baseColor[c] : baseColor[c] * (1 - metallic);
  return a;
}

std::string Material::describe() const {
  std::ostringstream s;
  s << "base (" << baseColor[0] << ", " << baseColor[1] << ", " << baseColor[2] << ")";
  if (lambertian) return s.str() + " lambertian";
  s << " metallic " << metallic << " specular " << specular << " tint " << specularTint << " roughness " << roughness
    << " sheen " << sheen << " sheenTint " << sheenTint << " clearcoat " << clearcoat << " gloss " << clearcoatGloss;
  return s.str();
}

PreparedMaterial::PreparedMaterial(const Material& m) {
  lambertian = m.lambertian;
  base = m.baseColor;
  metallic = m.metallic;
  roughness = std::max(m.roughness, 0.0f);
  const auto& b = m.baseColor;
  const float lum = 0.3f * b[0] + 0.6f * b[1] + 0.1f * b[2];
  for (int c = 0; c < 3; ++c) {
    const float tint = lum > 0 ? b[c] / lum : 1.0f;
    spec0[c] = mixf(m.specular * 0.08f * mixf(1, tint, m.specularTint), b[c], m.metallic);
    sheenColor[c] = mixf(1, tint, m.sheenTint);
  }
  spec0Grey = std::min(1.0f, 0.3f * spec0[0] + 0.6f * spec0[1] + 0.1f * spec0[2]);
  alpha = std::max(0.0004f, roughness * roughness);
  alphaG = (0.5f + 0.5f * roughness) * (0.5f + 0.5f * roughness);
  sheen = m.sheen;
  clearcoat = m.clearcoat;
  clearcoatAlpha = mixf(0.1f, 0.001f, m.clearcoatGloss);
  diffuseEnergyBias = 0.5f * roughness;
  diffuseEnergyFactor = mixf(1.0f, 1.0f / 1.51f, roughness);
}

void evaluateBrdf(const PreparedMaterial& m, const Vec3& n, const Vec3& l, const Vec3& v, int channels, float* f) {
  const float nDotL = n.dot(l), nDotV = n.dot(v);
  if (nDotL <= 0 || nDotV <= 0) {
    for (int c = 0; c < channels; ++c) f[c] = 0;
    return;
  }
  if (m.lambertian) {
    for (int c = 0; c < channels; ++c) f[c] = m.base[c] / kPi;
    return;
  }
  const Vec3 h = (l + v).normalized();
  const float nDotH = std::min(1.0f, n.dot(h)), lDotH = std::clamp(l.dot(h), 0.0f, 1.0f);
  const float fl = schlickWeight(nDotL), fv = schlickWeight(nDotV), fh = schlickWeight(lDotH);

  // Base layer: renormalised Burley diffuse and sheen, coupled to the specular and clearcoat layers.
  const float fd90 = m.diffuseEnergyBias + 2 * lDotH * lDotH * m.roughness;
  const float fd = mixf(1, fd90, fl) * mixf(1, fd90, fv) * m.diffuseEnergyFactor;
  const float specIn = m.spec0Grey + (1 - m.spec0Grey) * fl, specOut = m.spec0Grey + (1 - m.spec0Grey) * fv;
  const float coatIn = 0.25f * m.clearcoat * (0.04f + 0.96f * fl), coatOut = 0.25f * m.clearcoat * (0.04f + 0.96f * fv);
  const float coat = (1 - coatIn) * (1 - coatOut);
  const float baseWeight = (1 - m.metallic) * (1 - specIn) * (1 - specOut) * coat;
  const float diffuse = baseWeight * fd / kPi;
  const float sheen = baseWeight * fh * m.sheen;

  // Specular layer: GGX with Smith masking (Burley's alpha_g remapping for analytic lights).
  const float specDG = ggx(nDotH, m.alpha) * smithOverCos(nDotL, m.alphaG) * smithOverCos(nDotV, m.alphaG) * coat;

  // Clearcoat: GTR1, fixed F0 = 0.04, alpha_g 0.25.
  float clear = 0;
  if (m.clearcoat > 0) {
    clear = 0.25f * m.clearcoat * gtr1(nDotH, m.clearcoatAlpha) * (0.04f + 0.96f * fh) * smithOverCos(nDotL, 0.25f) *
            smithOverCos(nDotV, 0.25f);
  }
  for (int c = 0; c < channels; ++c) {
    const float fresnel = m.spec0[c] + (1 - m.spec0[c]) * fh;
    f[c] = diffuse * m.base[c] + sheen * m.sheenColor[c] + specDG * fresnel + clear;
  }
}

float specularDirectionalAlbedo(const PreparedMaterial& m, float nDotV) {
  if (m.lambertian || nDotV <= 0) return 0;
  const float r = m.roughness;
  const float r0 = -r + 1, r1 = -0.0275f * r + 0.0425f, r2 = -0.572f * r + 1.04f, r3 = 0.022f * r - 0.04f;
  const float a004 = std::min(r0 * r0, std::exp2(-9.28f * nDotV)) * r0 + r1;
  const float scale = -1.04f * a004 + r2, bias = 1.04f * a004 + r3;
  return std::clamp(m.spec0Grey * scale + bias, 0.0f, 1.0f);
}

MaterialFamily parseMaterialFamily(const std::string& name) {
  for (auto f : {MaterialFamily::Diffuse, MaterialFamily::Specular, MaterialFamily::Metallic, MaterialFamily::Glossy,
                 MaterialFamily::Mixed, MaterialFamily::Lambertian})
    if (familyName(f) == name) return f;
  throw clps::Error("unknown material family '" + name +
                    "' (expected diffuse, specular, metallic, glossy, mixed or lambertian)");
}

std::string familyName(MaterialFamily f) {
  switch (f) {
    case MaterialFamily::Diffuse: return "diffuse";
    case MaterialFamily::Specular: return "specular";
    case MaterialFamily::Metallic: return "metallic";
    case MaterialFamily::Glossy: return "glossy";
    case MaterialFamily::Mixed: return "mixed";
    case MaterialFamily::Lambertian: return "lambertian";
  }
  return "?";
}

Material sampleMaterial(MaterialFamily family, Rng& rng, bool colour, const BaseColourRange& base) {
  if (family == MaterialFamily::Mixed) {
    const double u = rng.uniform();
    family = u < 0.25 ? MaterialFamily::Diffuse
                      : u < 0.5 ? MaterialFamily::Specular : u < 0.7 ? MaterialFamily::Metallic : MaterialFamily::Glossy;
  }
  Material m;
  // The log-uniform draw is decided once per material, so a colour stays of one kind.
  const bool logDraw = base.logChance > 0 && rng.chance(base.logChance);
  auto draw = [&] { return static_cast<float>(logDraw ? rng.logUniform(base.min, 1.0) : rng.uniform(base.min, 1.0)); };
  const float grey = draw();
  for (int c = 0; c < 3; ++c) m.baseColor[c] = colour ? draw() : grey;
  auto rough01 = [&] { return static_cast<float>(rng.uniform(kMinRoughness, 1.0)); };
  m.sheen = static_cast<float>(rng.uniform());
  m.sheenTint = static_cast<float>(rng.uniform());
  switch (family) {
    case MaterialFamily::Lambertian:
      m.lambertian = true;
      m.sheen = 0;
      break;
    case MaterialFamily::Diffuse:
      m.metallic = 0;
      m.specular = static_cast<float>(rng.uniform());
      m.roughness = rough01();
      break;
    case MaterialFamily::Specular:
      m.metallic = 0;
      m.specular = static_cast<float>(rng.uniform(0, 4));
      m.roughness = rough01();
      break;
    case MaterialFamily::Metallic:
      m.metallic = 1;
      m.specular = static_cast<float>(rng.uniform());
      m.roughness = static_cast<float>(rng.uniform(0.3, 0.7));
      break;
    case MaterialFamily::Glossy: {
      const double kind = rng.uniform();
      m.metallic = kind < 0.4 ? 0.0f : kind < 0.7 ? 1.0f : static_cast<float>(rng.uniform());
      m.specular = static_cast<float>(rng.uniform(0, 2));
      m.specularTint = static_cast<float>(rng.uniform());
      m.roughness = static_cast<float>(rng.uniform(kMinRoughness, 0.2));
      m.clearcoat = rng.chance(0.3) ? static_cast<float>(rng.uniform()) : 0.0f;
      m.clearcoatGloss = static_cast<float>(rng.uniform());
      break;
    }
    case MaterialFamily::Mixed: break;
  }
  return m;
}

}  // namespace clps::render
