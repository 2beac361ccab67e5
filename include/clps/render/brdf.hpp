// The Disney principled BRDF (Burley 2012), isotropic, as the renderer evaluates it, and the
// sampling of materials that covers CyclesPS' three families and beyond (docs/renderer.md).
//
// Conventions: n, l, v are unit vectors in camera coordinates (x right, y up, z toward the
// camera); l points toward the light, v toward the camera. evaluate() returns f(l, v) per colour
// channel WITHOUT the cosine. The renderer's pixel value is pi * f * max(0, n.l) per unit light
// intensity, so a white Lambertian surface facing a unit light reads 1.
//
// Differences from Burley's reference code, each for energy conservation (tests/render/
// test_brdf.cpp checks albedo <= 1 for every material the samplers draw):
//   - the diffuse lobe is Frostbite's renormalised Burley diffuse (Lagarde & de Rousiers 2014):
//     the retro-reflection term is kept, its energy gain removed;
//   - diffuse and sheen are scaled by (1 - F(n.l)) (1 - F(n.v)) with F the Schlick Fresnel of the
//     specular layer's grey reflectance (Ashikhmin-Shirley-style coupling, reciprocal): what the
//     specular layer reflects is not available to the layer below;
//   - the whole base is scaled likewise by the clearcoat's Fresnel.
// Subsurface and anisotropy are not modelled (CyclesPS left them out as well).
#pragma once

#include <array>
#include <string>

#include "clps/render/random.hpp"

namespace clps::render {

struct Material {
  std::array<float, 3> baseColor{0.5f, 0.5f, 0.5f};  // linear RGB, 0..1
  float metallic = 0, specular = 0.5f, specularTint = 0, roughness = 0.5f;
  float sheen = 0, sheenTint = 0.5f, clearcoat = 0, clearcoatGloss = 1;
  bool lambertian = false;  // pure Lambertian base colour / pi (for tests and baselines)

  // Linear blend of the parameters (Burley's parameters are designed to be interpolated).
  static Material lerp(const Material& a, const Material& b, float t);
  // Diffuse albedo (what inter-reflections carry), per channel.
  std::array<float, 3> diffuseAlbedo() const;
  std::string describe() const;
};

// Material-dependent constants of the evaluation, computed once per material.
struct PreparedMaterial {
  std::array<float, 3> base{}, spec0{}, sheenColor{};
  float metallic = 0, spec0Grey = 0, alpha = 0, alphaG = 0, sheen = 0, clearcoat = 0, clearcoatAlpha = 0;
  float diffuseEnergyBias = 0, diffuseEnergyFactor = 1, roughness = 0;
  bool lambertian = false;
  explicit PreparedMaterial(const Material& m);
  PreparedMaterial() = default;
};

// f(l, v) for normal n, per channel (channels = 1 evaluates channel 0 only: grey materials).
// Zero when l or v is below the surface.
void evaluateBrdf(const PreparedMaterial& m, const Vec3& n, const Vec3& l, const Vec3& v, int channels, float* f);

// Directional albedo of the specular layer in the mirror direction (Karis' analytic fit of the
// split-sum GGX integral, "Physically based shading on mobile", 2014), grey: the weight of light
// arriving from the mirror direction in the inter-reflection model.
float specularDirectionalAlbedo(const PreparedMaterial& m, float nDotV);

// The material families of the training data (training-data.md's table) plus the ones CyclesPS
// lacks. Roughness lower bound 0.02 (GGX alpha 4e-4).
enum class MaterialFamily { Diffuse, Specular, Metallic, Glossy, Mixed, Lambertian };
MaterialFamily parseMaterialFamily(const std::string& name);  // throws clps::Error listing the names
std::string familyName(MaterialFamily f);

// Draws one material of a family. `colour`: independent RGB base colour, else grey.
//   Diffuse   metallic 0, specular 0..1, roughness 0..1, sheen 0..1   (CyclesPS diffuse set)
//   Specular  metallic 0, specular 0..4, roughness 0..1, sheen 0..1   (CyclesPS specular set)
//   Metallic  metallic 1, specular 0..1, roughness 0.3..0.7          (CyclesPS metallic set)
//   Glossy    beyond CyclesPS: roughness 0.02..0.2, metallic 0 or 1 or 0..1, specular tint,
//             clearcoat 0..1 (smooth plastics and polished metals: DiLiGenT's Reading, Cow)
//   Mixed     one of the above drawn with weights 0.25/0.25/0.2/0.3
// Roughness "0..1" is drawn 0.02..1 (alpha >= 4e-4).
// The base colour (each channel with `colour`, else grey) is uniform in [min, 1], or with
// probability `logChance` log-uniform in [min, 1] (dark paints and plastics are then common).
struct BaseColourRange {
  double min = 0.05, logChance = 0;
};
Material sampleMaterial(MaterialFamily family, Rng& rng, bool colour, const BaseColourRange& base = {});

}  // namespace clps::render
