// The renderer: radiance of a SurfaceGrid under directional lights with attached and cast
// shadows, one-bounce inter-reflections and an ambient term; then the sensor (exposure, shot and
// read noise, saturation, quantisation). docs/renderer.md justifies each approximation.
//
// Pixel value per unit light intensity (before the sensor), for a pixel with normal n, material
// m, light l, view v = (0, 0, 1):
//   direct    pi f_m(l, v) max(0, n.l) V(l)        V: 0 when the height field blocks the ray
//   diffuse   rho_d(m) sum_k (4/K) max(0, n.d_k) B(q_k, l)     one bounce, K fixed directions d_k
//             (a set closed under quarter turns about the view axis), q_k the first surface the
//             ray from the pixel along d_k meets, B(q, l) = rho_d(q) max(0, n_q.l) V_q(l) its
//             direct diffuse radiosity (on a coarse grid of stride `coarseStride`, interpolated
//             bilinearly at the hit)
//   mirror    a_s(m, n.v) * pi f_q(l, -r) max(0, n_q.l) V_q(l)   r the mirror direction of v, q
//             the surface it meets, a_s the specular layer's directional albedo (split-sum)
// Edge pixels average their four sub-samples' direct terms (uncovered ones are black background).
#pragma once

#include <cstdint>
#include <vector>

#include "clps/render/geometry.hpp"
#include "clps/render/lights.hpp"

namespace clps::render {

struct RenderOptions {
  bool castShadows = true;
  bool interreflections = true;
  int indirectDirections = 24;  // K, a multiple of 4 (at most 32)
  int coarseStride = 5;         // radiosity grid of the diffuse bounce, pixels (odd: see coarseOffset)
  float shadowBias = 0.1f;      // pixels above the surface where shadow rays start
};

class SceneRenderer {
 public:
  // `lights`: directions as rendered. `channels`: 1 (grey materials) or 3.
  SceneRenderer(const SurfaceGrid& grid, std::vector<Vec3> lights, RenderOptions options, int channels);

  const SurfaceGrid& grid() const { return grid_; }
  int channels() const { return channels_; }
  size_t numLights() const { return lights_.size(); }

  // Radiance per unit light intensity of pixel (row, col) under lights lightIndex[0..n):
  // out[k * channels + c]. Pixels that see no surface give 0. Not thread-safe (lazy caches):
  // one renderer per thread.
  void shadePixel(int row, int col, const int* lightIndex, int n, float* out);

  // Diffuse albedo times coverage of a pixel (what the ambient term lights), per channel.
  std::array<float, 3> ambientAlbedo(int row, int col) const;

  // True when the ray from grid position (col, row) at height z toward d meets the surface.
  bool occluded(float col, float row, float z, const Vec3& d) const;
  // The first surface point the ray meets: grid position of the hit.
  bool trace(float col, float row, float z, const Vec3& d, float& hitCol, float& hitRow) const;
  // Cast shadow of the pixel centre under light j (false where n.l <= 0: attached, not cast).
  bool castShadow(int row, int col, int light) const;

 private:
  struct Indirect {
    bool ready = false;
    int count = 0;  // entries: each hit spreads over its 4 nearest coarse points (bilinear)
    uint16_t coarse[128];
    float weight[128];
    int mirrorPixel = -1;
    float mirrorWeight = 0;
    Vec3 mirrorOut;  // from the mirror hit toward the pixel
  };
  float heightAt(float col, float row) const;
  bool march(float col, float row, float z, const Vec3& d, float& hitCol, float& hitRow) const;
  const Indirect& indirect(size_t pixel);
  const float* radiosity(int light);  // [coarse points][channels] for light j
  void directAt(const Vec3& n, const PreparedMaterial& m, float col, float row, float z, int light, float weight,
                float* acc) const;

  const SurfaceGrid& grid_;
  std::vector<Vec3> lights_;
  RenderOptions options_;
  int channels_;
  std::vector<Vec3> directions_;  // the K gather directions
  // The coarse radiosity grid: points at offset + k * stride in each axis, offset chosen so that
  // the set is symmetric about the grid's centre (2 offset = size - 1 mod stride, stride odd):
  // the diffuse bounce then commutes with quarter turns of a square grid too.
  int coarseW_ = 0, coarseH_ = 0, offsetX_ = 0, offsetY_ = 0, stride_ = 1;
  std::vector<Indirect> indirect_;
  std::vector<float> radiosity_;
  std::vector<uint8_t> radiosityReady_;
  // Max of the heights within kSkipRadius + 2 pixels (Chebyshev) of each pixel: a ray above it
  // can advance kSkipRadius steps at once without meeting the surface.
  static constexpr int kSkipRadius = 4;
  std::vector<float> nearMax_;
  // Heights padded by one row and column, background -1e30: plain bilinear interpolation, so
  // the surface spans the cells whose four corners are all surface.
  std::vector<float> padded_;
};

// Sensor model: value' = quantise(clip(exposure * value + noise)).
struct SensorModel {
  double exposure = 1;
  double fullWell = 0;   // electrons at full scale (shot-noise variance = value / fullWell); 0: none
  double readNoise = 0;  // standard deviation of read noise, fraction of full scale
  int bits = 16;         // 8 or 16; 0: no quantisation
  bool saturate = true;  // clip to [0, 1]
  float apply(float radiance, Rng& rng) const;
};

// A whole scene rendered: radiance * light intensity (+ ambient), noise-free, before exposure.
struct RenderedImages {
  int width = 0, height = 0, channels = 1;
  std::vector<float> values;  // [numLights][height][width][channels]
};
// Renders every pixel under every light of `lights` (intensities applied), with `ambient` times
// the pixel's albedo added to each image, on `threads` threads (0: hardware concurrency). The
// result does not depend on the number of threads.
RenderedImages renderAll(const SurfaceGrid& grid, const LightSet& lights, const RenderOptions& options, int channels,
                         float ambient, int threads = 0);

// Applies the sensor to every value; pixel (j, p, c)'s noise comes from hash(seed, j, p, c), so
// the result is independent of threads and order.
void applySensor(RenderedImages& images, const SensorModel& sensor, uint64_t seed);

// The exposure that puts the given quantile of the object's values at `level` (e.g. 0.99 at 0.9).
double exposureForQuantile(const RenderedImages& images, const std::vector<uint8_t>& mask, double quantile, double level);

}  // namespace clps::render
