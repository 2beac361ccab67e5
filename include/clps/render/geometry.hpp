// Scene geometry for the renderer: analytic height-field shapes with exact normals (analytic
// derivatives), surface details, materials varying over Voronoi cells, and their rasterisation
// into a SurfaceGrid seen by an orthographic camera.
//
// Units and axes: one unit = one pixel. World x right, y up, z toward the camera (docs/method.md); the
// grid's row r, column c has its centre at x = c - (W-1)/2, y = (H-1)/2 - r. A surface is a height
// z(x, y); its normal is (-dz/dx, -dz/dy, 1) normalised. Several shapes form a scene by union:
// the highest surface at (x, y) is the visible one, so overlapping shapes give depth
// discontinuities and occluding contours; where no shape is defined is empty background.
#pragma once

#include <array>
#include <cstdint>
#include <limits>
#include <vector>

#include "clps/render/brdf.hpp"
#include "clps/render/random.hpp"

namespace clps::render {

// A painted pattern over a material field: the base colour is multiplied by a factor in
// [floor, 1] that varies at the scale of a pixel or of a few pixels (paint, print, dirt), so
// that neighbours inside one 5 x 5 patch can differ in albedo by up to 1 / floor.
//   Noise   value noise on a lattice of `scale` px, bilinear: soft speckle
//   Paint   the same noise thresholded at `threshold`: two-tone patches with hard edges
//   Stripes |sin| of a line coordinate of period `scale` px, thresholded: painted lines
enum class PatternKind { Noise, Paint, Stripes };
constexpr float kMinPaintedBase = 0.01f;
struct AlbedoPattern {
  PatternKind kind = PatternKind::Noise;
  float floor = 1, scale = 2, threshold = 0.5f, nx = 1, ny = 0;
  uint64_t seed = 0;
  float factor(float x, float y) const;  // in [floor, 1]
};

// Materials over a shape: each Voronoi site carries one material; `blend` > 0 (pixels) mixes the
// two nearest sites' parameters near their common border (smooth blends), 0 gives hard cells;
// `patterns` (if any) multiply the base colour (down to kMinPaintedBase at most).
struct MaterialField {
  std::vector<Material> materials;            // one per site
  std::vector<std::array<float, 2>> sites;    // world (x, y)
  float blend = 0;
  std::vector<AlbedoPattern> patterns;
  Material at(float x, float y) const;
  Material cellMaterial(float x, float y) const;  // without the patterns
};

struct Bump {
  float x = 0, y = 0, amp = 0, sigma = 1;
};
struct Wave {
  float kx = 0, ky = 0, phase = 0, amp = 0;  // amp * sin(kx x + ky y + phase)
};

// Additive detail on a shape's height.
//   Waves  sum of sinusoids (multi-scale noise)       Bumps  sum of Gaussians
//   Crease amp * |d| (a V ridge or valley: a normal discontinuity), d = nx x + ny y - offset;
//          amp up to +-3: steep folds whose walls shadow and light each other
//   Groove -amp * exp(-d^2 / (2 width^2)) (thin grooves: width ~ 1 px)
//   Step   +amp where d > 0 (a depth discontinuity inside the object)
enum class DetailKind { Waves, Bumps, Crease, Groove, Step };
struct Detail {
  DetailKind kind = DetailKind::Waves;
  float nx = 1, ny = 0, offset = 0, amp = 0, width = 1;
  std::vector<Wave> waves;
  std::vector<Bump> bumps;
};

// Base shapes, in a frame centred at (cx, cy), rotated by `angle` (radians) in the image plane:
//   Plane        z = cz + gx x + gy y, everywhere
//   Ellipsoid    z = cz + c sqrt(1 - (u/a)^2 - (v/b)^2) (a sphere when a = b = c)
//   Superquadric z = cz + c (1 - |u/a|^p - |v/b|^p)^(1/p)
//   Blobs        z = cz + sum of Gaussian bumps - threshold, where positive
//   Bowl         concave: z = cz - c sqrt(1 - (r/a)^2) inside radius a, and a lip (half torus of
//                tube radius `rim`) around it
enum class ShapeKind { Plane, Ellipsoid, Superquadric, Blobs, Bowl };
struct Shape {
  ShapeKind kind = ShapeKind::Ellipsoid;
  float cx = 0, cy = 0, cz = 0, a = 10, b = 10, c = 10, angle = 0, exponent = 2;
  float gx = 0, gy = 0, rim = 0, threshold = 0;
  std::vector<Bump> blobs;  // Blobs: relative to (cx, cy)
  std::vector<Detail> details;
  MaterialField material;
};

struct SceneDescription {
  std::vector<Shape> shapes;
};

// Height and gradient of one shape at world (x, y); false where the shape is not defined.
bool evaluateShape(const Shape& s, float x, float y, float& z, float& zx, float& zy);
// The visible shape at (x, y): its index (or -1), height and gradient.
int evaluateScene(const SceneDescription& scene, float x, float y, float& z, float& zx, float& zy);

constexpr float kNoSurface = -std::numeric_limits<float>::infinity();

// The scene as the camera sees it, one sample per pixel centre; pixels whose neighbourhood holds
// a contour, a crease or a depth jump ("edge pixels") also carry four sub-samples at
// (+-1/4, +-1/4) so that their radiance mixes what the pixel's footprint covers (mixtures of
// normals at edges, partial coverage at the object's outline).
struct SurfaceGrid {
  int width = 0, height = 0;
  std::vector<float> depth;              // [H][W] height z, kNoSurface on the background
  std::vector<Vec3> normal;              // [H][W] unit normal at the pixel centre (0 outside)
  std::vector<uint8_t> mask;             // [H][W] 1 where the pixel centre sees a surface
  std::vector<PreparedMaterial> material;  // [H][W]
  struct SubSamples {
    Vec3 normal[4];
    float depth[4];
    PreparedMaterial material[4];
    uint8_t covered[4];
  };
  std::vector<int> subIndex;  // [H][W] index into sub, -1: none
  std::vector<SubSamples> sub;
  float minDepth = 0, maxDepth = 0;  // over the surface

  size_t index(int row, int col) const { return static_cast<size_t>(row) * width + col; }
  bool inside(int row, int col) const { return row >= 0 && row < height && col >= 0 && col < width && mask[index(row, col)]; }
  // World position of a pixel centre.
  float worldX(float col) const { return col - 0.5f * (width - 1); }
  float worldY(float row) const { return 0.5f * (height - 1) - row; }
};

// Rasterises `scene` into a width x height grid; the view is rotated by `rotationDegrees` about
// the view axis (counter-clockwise as the camera sees it: the scene point at world p appears at
// Rz(t) p, its normal rotated alike). Quarter turns use exact cosines. `edgeSubSamples` turns the
// sub-samples of edge pixels on.
SurfaceGrid rasterise(const SceneDescription& scene, int width, int height, double rotationDegrees = 0,
                      bool edgeSubSamples = true);

// ---- random scenes --------------------------------------------------------------------------

struct SceneSampling {
  MaterialFamily family = MaterialFamily::Mixed;
  bool colour = false;
  // Mean size of a material cell in pixels is drawn log-uniformly in this range.
  float minCellSize = 4, maxCellSize = 48;
  BaseColourRange baseColour;  // base colours of the sampled materials
  // Probability that a material field carries a painted albedo pattern (AlbedoPattern).
  double patternChance = 0;
  // Probability that a shape gets concave details beyond the defaults: cavities (deep Gaussian
  // pits with steep walls) and steep V folds, with their cast shadows and inter-reflections.
  double concaveChance = 0;
};

// A random scene for a grid of size x size pixels: objects against an empty background, objects
// on a tilted ground, overlapping objects, crops of large objects, or a detailed terrain filling
// the view; with waves, bumps, creases, grooves and steps (docs/renderer.md gives the weights).
SceneDescription sampleScene(Rng& rng, int size, const SceneSampling& options);

// A random material field over a disc of radius `extent` around (cx, cy).
MaterialField sampleMaterialField(Rng& rng, float cx, float cy, float extent, const SceneSampling& options);
// A random painted pattern: kind, darkest factor 0.1-0.6, scale 0.7-8 px (log-uniform).
AlbedoPattern randomAlbedoPattern(Rng& rng);

// The held-out shapes of the synthetic test suite, for a size x size image: a sphere, a
// turtle-like blobby shape, a concave bowl. Materials are set by the caller.
enum class SuiteShape { Sphere, Turtle, Bowl };
SceneDescription suiteShape(SuiteShape shape, int size);

}  // namespace clps::render
