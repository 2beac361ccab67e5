// Path-traced mesh scenes (docs/renderer.md, "Mesh scenes"): 1-3 triangle meshes turned at
// random in SO(3), scaled and placed so that they overlap and occlude each other, optionally
// before a backdrop or on a floor; materials in 3D Voronoi cells on the surface, painted
// patterns as solid textures, small-scale normal detail in each surface's tangent frame; light
// transport by Embree: primary rays, a shadow ray per light, and path tracing with next-event
// estimation toward every light, whose bounce vertices are sampled once per pixel and shared by
// all the scene's lights.
//
// Conventions are the height-field renderer's (docs/conventions.md): orthographic camera looking
// down -z, camera coordinates x right, y up, z toward the camera, one unit of length is one
// pixel, pixel (row r, column c) has its centre at x = c - (W-1)/2, y = (H-1)/2 - r; a pixel's
// value per unit light intensity is pi * f * max(0, n.l) for direct light, so a white Lambertian
// surface facing a unit light reads 1.
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <optional>
#include <vector>

#include "clps/render/brdf.hpp"
#include "clps/render/mesh.hpp"
#include "clps/render/random.hpp"

namespace clps::render {

struct Rotation3 {
  std::array<float, 9> m{1, 0, 0, 0, 1, 0, 0, 0, 1};  // row-major
  Vec3 apply(const Vec3& p) const {
    return {m[0] * p.x + m[1] * p.y + m[2] * p.z, m[3] * p.x + m[4] * p.y + m[5] * p.z,
            m[6] * p.x + m[7] * p.y + m[8] * p.z};
  }
  static Rotation3 uniform(Rng& rng);  // uniform in SO(3) (a unit quaternion from four normals)
  static Rotation3 aboutAxis(const Vec3& axis, double radians);
};

// world = rotation (scale p) + offset
struct Placement {
  Rotation3 rotation;
  float scale = 1;
  Vec3 offset;
  Vec3 apply(const Vec3& p) const { return rotation.apply(p * scale) + offset; }
};

// Small-scale relief as a perturbation of the shading normal: a height h(p) over 3D space whose
// gradient, projected onto the surface's tangent plane, tilts the normal (n' = normalise(n -
// grad_t h)); the geometry the rays hit is unchanged.
struct NormalDetail {
  struct Wave { Vec3 k; float amplitude = 0, phase = 0; };            // h += a sin(k.p + phase)
  struct Bump { Vec3 centre; float sigma = 1, amplitude = 0; };       // h += a exp(-|p - c|^2 / 2 s^2)
  struct Groove { Vec3 normal; float offset = 0, width = 1, depth = 0; };  // h -= depth exp(-d^2 / 2 w^2), d = normal.p - offset
  std::vector<Wave> waves;
  std::vector<Bump> bumps;
  std::vector<Groove> grooves;
  bool empty() const { return waves.empty() && bumps.empty() && grooves.empty(); }
  Vec3 gradient(const Vec3& p) const;
  Vec3 perturb(const Vec3& p, const Vec3& n) const;
};

// A painted pattern as a solid texture: the base colour is multiplied by a factor in [floor, 1]
// from value noise on a 3D lattice (speckle), the same thresholded (two-tone paint) or stripes.
struct SolidPattern {
  enum class Kind { Speckle, TwoTone, Stripes } kind = Kind::Speckle;
  float floor = 0.3f, scale = 4, threshold = 0.5f;
  Vec3 stripeDirection{1, 0, 0};
  uint64_t seed = 1;
  float factor(const Vec3& p) const;
};

// Materials on a surface: each point takes the material of its nearest site (3D Voronoi cells),
// times the pattern's factor on the base colour when there is one.
struct SurfaceMaterials {
  std::vector<Vec3> sites;          // world coordinates
  std::vector<Material> materials;  // one per site
  std::optional<SolidPattern> pattern;
  static SurfaceMaterials uniform(const Material& m);  // one material everywhere
};

struct MeshScene {
  struct Surface {
    std::shared_ptr<const TriangleMesh> mesh;
    Placement placement;
    SurfaceMaterials materials;
    NormalDetail detail;
  };
  int width = 64, height = 64;
  std::vector<Surface> surfaces;
};

struct PathTracing {
  int bounces = 2;          // indirect path vertices after the primary hit (0: direct light only)
  int pathsPerPixel = 2;    // light-independent paths per pixel; each vertex serves every light
  bool edgeSamples = true;  // 4 primary sub-samples at (+-1/4, +-1/4) px on edge pixels
  bool shadows = true;      // cast shadows (attached shadows always)
  int channels = 1;         // 1: grey (channel 0 of grey materials), 3: RGB
  int threads = 1;          // rows shared among this many threads (0: all cores); the result does not depend on it
  // The indirect light averaged over the (2 r + 1)^2 window's pixels of the same surface with a
  // similar normal (within ~18 degrees) within 0.75 px of its tangent plane: r = 0 none. Cuts the noise of few paths.
  int indirectFilterRadius = 0;
};

// What one render of a scene under a set of lights holds.
struct MeshRender {
  int width = 0, height = 0, lights = 0, channels = 1;
  std::vector<float> values;    // [H][W][L][channels], per unit light intensity
  std::vector<uint8_t> mask;    // the pixel centre's primary ray hits a surface
  std::vector<Vec3> normals;    // the shading normal there, facing the camera (0 where not covered)
  std::vector<float> depth;     // z of that hit (0 where not covered)
  std::vector<std::array<float, 3>> diffuseAlbedo;  // the ambient term's albedo: coverage-weighted mean over the pixel's samples
  int64_t rays = 0;             // rays traced (primary, bounce and shadow)
  size_t pixel(int row, int col) const { return static_cast<size_t>(row) * width + col; }
  float value(int row, int col, int light, int channel = 0) const {
    return values[(pixel(row, col) * lights + light) * channels + channel];
  }
};

// The scene as an Embree BVH, built once; rendering is const and may run on several threads.
class MeshSceneRenderer {
 public:
  explicit MeshSceneRenderer(const MeshScene& scene);
  ~MeshSceneRenderer();
  MeshSceneRenderer(const MeshSceneRenderer&) = delete;
  MeshSceneRenderer& operator=(const MeshSceneRenderer&) = delete;

  // Every pixel under every light (`lights`: unit directions toward the lights). Deterministic:
  // pixel p's paths come from hash(seed, p), whatever the threads.
  MeshRender render(const std::vector<Vec3>& lights, const PathTracing& options, uint64_t seed) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace clps::render
