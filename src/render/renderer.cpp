#include "clps/render/renderer.hpp"

#include <algorithm>
#include <cmath>
#include <exception>
#include <thread>

#include "clps/runtime/error.hpp"

namespace clps::render {
namespace {

constexpr float kPi = 3.14159265358979f;
const Vec3 kView{0, 0, 1};

// K directions over the whole sphere, a Fibonacci set on one quadrant of azimuths repeated at
// the four quarter turns: rendering commutes exactly with quarter turns of the view.
std::vector<Vec3> gatherDirections(int k) {
  const int base = std::max(1, k / 4);
  std::vector<Vec3> out;
  for (int q = 0; q < 4; ++q) {
    for (int i = 0; i < base; ++i) {
      const double z = 1 - 2 * (i + 0.5) / base;
      const double r = std::sqrt(std::max(0.0, 1 - z * z));
      const double phi = std::fmod(i * 2.39996322972865332, M_PI / 2) + q * M_PI / 2;
      out.push_back(Vec3{static_cast<float>(r * std::cos(phi)), static_cast<float>(r * std::sin(phi)), static_cast<float>(z)});
    }
  }
  return out;
}

}  // namespace

SceneRenderer::SceneRenderer(const SurfaceGrid& grid, std::vector<Vec3> lights, RenderOptions options, int channels)
    : grid_(grid), lights_(std::move(lights)), options_(options), channels_(channels) {
  if (channels != 1 && channels != 3) throw clps::Error("renderer: channels must be 1 or 3");
  if (options_.indirectDirections > 32) options_.indirectDirections = 32;
  directions_ = gatherDirections(options_.indirectDirections);
  stride_ = std::max(1, options_.coarseStride) | 1;  // odd
  auto symmetricOffset = [&](int size) {
    for (int a = 0; a < stride_; ++a)
      if ((2 * a - (size - 1)) % stride_ == 0) return a;
    return 0;
  };
  offsetX_ = symmetricOffset(grid.width), offsetY_ = symmetricOffset(grid.height);
  coarseW_ = std::max(1, (grid.width - 1 - offsetX_) / stride_ + 1);
  coarseH_ = std::max(1, (grid.height - 1 - offsetY_) / stride_ + 1);
  // Indirect::coarse indexes the lattice with 16 bits.
  if (options_.interreflections && static_cast<long>(coarseW_) * coarseH_ > 65535)
    throw clps::Error("renderer: " + std::to_string(grid.width) + " x " + std::to_string(grid.height) +
                      " pixels need more than 65535 radiosity points at coarse stride " + std::to_string(stride_) +
                      "; use a larger stride or a smaller image");
  padded_.assign((static_cast<size_t>(grid.width) + 1) * (grid.height + 1), -1e30f);
  for (int r = 0; r < grid.height; ++r)
    for (int c = 0; c < grid.width; ++c)
      if (grid.mask[grid.index(r, c)]) padded_[static_cast<size_t>(r) * (grid.width + 1) + c] = grid.depth[grid.index(r, c)];
  // nearMax_: separable max filter of the heights (background: -inf) over the skip window.
  {
    const int w = grid.width, h = grid.height, rad = kSkipRadius + 2;
    std::vector<float> tmp(grid.depth.size(), kNoSurface);
    nearMax_.assign(grid.depth.size(), kNoSurface);
    for (int r = 0; r < h; ++r)
      for (int c = 0; c < w; ++c) {
        float m = kNoSurface;
        for (int k = std::max(0, c - rad); k <= std::min(w - 1, c + rad); ++k) m = std::max(m, grid.depth[grid.index(r, k)]);
        tmp[grid.index(r, c)] = m;
      }
    for (int r = 0; r < h; ++r)
      for (int c = 0; c < w; ++c) {
        float m = kNoSurface;
        for (int k = std::max(0, r - rad); k <= std::min(h - 1, r + rad); ++k) m = std::max(m, tmp[grid.index(k, c)]);
        nearMax_[grid.index(r, c)] = m;
      }
  }
  if (options_.interreflections) {
    indirect_.resize(grid.depth.size());
    radiosity_.assign(lights_.size() * coarseW_ * coarseH_ * channels_, 0.0f);
    radiosityReady_.assign(lights_.size(), 0);
  }
}

float SceneRenderer::heightAt(float col, float row) const {
  // Callers keep 0 <= col <= width - 1 and 0 <= row <= height - 1.
  const int c0 = static_cast<int>(col), r0 = static_cast<int>(row);
  const float fc = col - c0, fr = row - r0;
  const size_t pw = static_cast<size_t>(grid_.width) + 1;
  const float* p = padded_.data() + static_cast<size_t>(r0) * pw + c0;
  const float top = p[0] + fc * (p[1] - p[0]), bottom = p[pw] + fc * (p[pw + 1] - p[pw]);
  return top + fr * (bottom - top);
}

bool SceneRenderer::march(float col, float row, float z, const Vec3& d, float& hitCol, float& hitRow) const {
  // Grid coordinates: columns grow with x, rows with -y. One-pixel steps in the image plane.
  const float dc = d.x, dr = -d.y, len = std::sqrt(dc * dc + dr * dr);
  if (len < 1e-4f) return false;  // (near-)vertical: a height field has no overhang to meet
  const float sc = dc / len, sr = dr / len, sz = d.z / len;
  float c = col, r = row, h = z;
  const float maxC = static_cast<float>(grid_.width - 1), maxR = static_cast<float>(grid_.height - 1);
  for (;;) {
    // Skip ahead while the ray stays above everything near it.
    const int nc = static_cast<int>(c + 0.5f), nr = static_cast<int>(r + 0.5f);
    if (nc >= 0 && nr >= 0 && nc < grid_.width && nr < grid_.height &&
        h + std::min(0.0f, kSkipRadius * sz) > nearMax_[grid_.index(nr, nc)]) {
      c += kSkipRadius * sc, r += kSkipRadius * sr, h += kSkipRadius * sz;
      if ((sz >= 0 && h > grid_.maxDepth) || (sz < 0 && h < grid_.minDepth)) return false;
      if (c < 0 || r < 0 || c > maxC || r > maxR) return false;
      continue;
    }
    c += sc, r += sr, h += sz;
    if ((sz >= 0 && h > grid_.maxDepth) || (sz < 0 && h < grid_.minDepth)) return false;
    if (c < 0 || r < 0 || c > maxC || r > maxR) return false;
    if (heightAt(c, r) > h) {
      hitCol = c, hitRow = r;
      return true;
    }
  }
}

bool SceneRenderer::occluded(float col, float row, float z, const Vec3& d) const {
  float hc, hr;
  return march(col, row, z + options_.shadowBias, d, hc, hr);
}

bool SceneRenderer::trace(float col, float row, float z, const Vec3& d, float& hitCol, float& hitRow) const {
  return march(col, row, z + options_.shadowBias, d, hitCol, hitRow);
}

bool SceneRenderer::castShadow(int row, int col, int light) const {
  const size_t i = grid_.index(row, col);
  if (!grid_.mask[i] || grid_.normal[i].dot(lights_[light]) <= 0) return false;
  return occluded(static_cast<float>(col), static_cast<float>(row), grid_.depth[i], lights_[light]);
}

void SceneRenderer::directAt(const Vec3& n, const PreparedMaterial& m, float col, float row, float z, int light,
                             float weight, float* acc) const {
  const Vec3& l = lights_[light];
  const float cosL = n.dot(l);
  if (cosL <= 0) return;
  if (options_.castShadows && occluded(col, row, z, l)) return;
  float f[3];
  evaluateBrdf(m, n, l, kView, channels_, f);
  const float k = kPi * cosL * weight;
  for (int c = 0; c < channels_; ++c) acc[c] += k * f[c];
}

const SceneRenderer::Indirect& SceneRenderer::indirect(size_t pixel) {
  Indirect& ind = indirect_[pixel];
  if (ind.ready) return ind;
  ind.ready = true;
  const int row = static_cast<int>(pixel / grid_.width), col = static_cast<int>(pixel % grid_.width);
  const Vec3 n = grid_.normal[pixel];
  const float z = grid_.depth[pixel];
  const float k = static_cast<float>(directions_.size());
  for (const Vec3& d : directions_) {
    const float w = n.dot(d);
    if (w <= 0) continue;
    float hc, hr;
    if (!trace(static_cast<float>(col), static_cast<float>(row), z, d, hc, hr)) continue;
    // Bilinear weights over the coarse lattice (clamped at its border).
    const float gx = std::clamp((hc - offsetX_) / stride_, 0.0f, static_cast<float>(coarseW_ - 1));
    const float gy = std::clamp((hr - offsetY_) / stride_, 0.0f, static_cast<float>(coarseH_ - 1));
    const int x0 = std::min(static_cast<int>(gx), std::max(0, coarseW_ - 2)), y0 = std::min(static_cast<int>(gy), std::max(0, coarseH_ - 2));
    const float fx = std::min(1.0f, gx - x0), fy = std::min(1.0f, gy - y0);
    const float wts[4] = {(1 - fx) * (1 - fy), fx * (1 - fy), (1 - fx) * fy, fx * fy};
    const int xs[4] = {x0, std::min(x0 + 1, coarseW_ - 1), x0, std::min(x0 + 1, coarseW_ - 1)};
    const int ys[4] = {y0, y0, std::min(y0 + 1, coarseH_ - 1), std::min(y0 + 1, coarseH_ - 1)};
    for (int t = 0; t < 4; ++t) {
      if (wts[t] <= 0) continue;
      ind.coarse[ind.count] = static_cast<uint16_t>(ys[t] * coarseW_ + xs[t]);
      ind.weight[ind.count] = 4 * w / k * wts[t];
      ++ind.count;
    }
  }
  const float weight = specularDirectionalAlbedo(grid_.material[pixel], n.z);
  if (weight > 0.01f) {
    const Vec3 r = n * (2 * n.z) - kView;
    float hc, hr;
    if (trace(static_cast<float>(col), static_cast<float>(row), z, r, hc, hr)) {
      const int qc = std::clamp(static_cast<int>(std::lround(hc)), 0, grid_.width - 1);
      const int qr = std::clamp(static_cast<int>(std::lround(hr)), 0, grid_.height - 1);
      if (grid_.mask[grid_.index(qr, qc)]) {
        ind.mirrorPixel = static_cast<int>(grid_.index(qr, qc));
        ind.mirrorWeight = weight;
        ind.mirrorOut = r * -1.0f;
      }
    }
  }
  return ind;
}

const float* SceneRenderer::radiosity(int light) {
  const size_t points = static_cast<size_t>(coarseW_) * coarseH_;
  float* b = radiosity_.data() + static_cast<size_t>(light) * points * channels_;
  if (radiosityReady_[light]) return b;
  radiosityReady_[light] = 1;
  const Vec3& l = lights_[light];
  for (int cr = 0; cr < coarseH_; ++cr) {
    for (int cc = 0; cc < coarseW_; ++cc) {
      const int row = offsetY_ + cr * stride_, col = offsetX_ + cc * stride_;
      const size_t i = grid_.index(row, col);
      float* out = b + (static_cast<size_t>(cr) * coarseW_ + cc) * channels_;
      if (!grid_.mask[i]) continue;
      const float cosL = grid_.normal[i].dot(l);
      if (cosL <= 0) continue;
      if (options_.castShadows && occluded(static_cast<float>(col), static_cast<float>(row), grid_.depth[i], l)) continue;
      const PreparedMaterial& m = grid_.material[i];
      for (int c = 0; c < channels_; ++c) out[c] = (m.lambertian ? m.base[c] : m.base[c] * (1 - m.metallic)) * cosL;
    }
  }
  return b;
}

void SceneRenderer::shadePixel(int row, int col, const int* lightIndex, int n, float* out) {
  std::fill(out, out + static_cast<size_t>(n) * channels_, 0.0f);
  const size_t i = grid_.index(row, col);
  const int subIdx = grid_.subIndex[i];
  if (!grid_.mask[i] && subIdx < 0) return;
  const float fc = static_cast<float>(col), fr = static_cast<float>(row);
  static const float kOffsets[4][2] = {{-0.25f, -0.25f}, {0.25f, -0.25f}, {-0.25f, 0.25f}, {0.25f, 0.25f}};
  // Direct light: the centre sample, or the mean of the sub-samples at edge pixels.
  for (int k = 0; k < n; ++k) {
    float* acc = out + static_cast<size_t>(k) * channels_;
    if (subIdx >= 0) {
      const auto& sub = grid_.sub[subIdx];
      for (int s = 0; s < 4; ++s)
        if (sub.covered[s])
          directAt(sub.normal[s], sub.material[s], fc + kOffsets[s][0], fr + kOffsets[s][1], sub.depth[s], lightIndex[k],
                   0.25f, acc);
    } else {
      directAt(grid_.normal[i], grid_.material[i], fc, fr, grid_.depth[i], lightIndex[k], 1.0f, acc);
    }
  }
  if (!options_.interreflections || !grid_.mask[i]) return;
  const Indirect& ind = indirect(i);
  const PreparedMaterial& m = grid_.material[i];
  float albedo[3];
  for (int c = 0; c < channels_; ++c) albedo[c] = m.lambertian ? m.base[c] : m.base[c] * (1 - m.metallic);
  float coverage = 1;
  if (subIdx >= 0) {
    const auto& sub = grid_.sub[subIdx];
    coverage = 0.25f * (sub.covered[0] + sub.covered[1] + sub.covered[2] + sub.covered[3]);
  }
  for (int k = 0; k < n; ++k) {
    float* acc = out + static_cast<size_t>(k) * channels_;
    const int j = lightIndex[k];
    if (ind.count > 0) {
      const float* b = radiosity(j);
      float e[3] = {0, 0, 0};
      for (int t = 0; t < ind.count; ++t)
        for (int c = 0; c < channels_; ++c) e[c] += ind.weight[t] * b[static_cast<size_t>(ind.coarse[t]) * channels_ + c];
      for (int c = 0; c < channels_; ++c) acc[c] += coverage * albedo[c] * e[c];
    }
    if (ind.mirrorPixel >= 0) {
      const size_t q = static_cast<size_t>(ind.mirrorPixel);
      const Vec3& l = lights_[j];
      const float cosQ = grid_.normal[q].dot(l);
      if (cosQ <= 0) continue;
      const float qc = static_cast<float>(q % grid_.width), qr = static_cast<float>(q / grid_.width);
      if (options_.castShadows && occluded(qc, qr, grid_.depth[q], l)) continue;
      float f[3];
      evaluateBrdf(grid_.material[q], grid_.normal[q], l, ind.mirrorOut, channels_, f);
      const float k2 = coverage * ind.mirrorWeight * kPi * cosQ;
      for (int c = 0; c < channels_; ++c) acc[c] += k2 * f[c];
    }
  }
}

std::array<float, 3> SceneRenderer::ambientAlbedo(int row, int col) const {
  std::array<float, 3> a{0, 0, 0};
  const size_t i = grid_.index(row, col);
  const int subIdx = grid_.subIndex[i];
  auto add = [&](const PreparedMaterial& m, float w) {
    for (int c = 0; c < 3; ++c) a[c] += w * (m.lambertian ? m.base[c] : m.base[c] * (1 - m.metallic));
  };
  if (subIdx >= 0) {
    const auto& sub = grid_.sub[subIdx];
    for (int s = 0; s < 4; ++s)
      if (sub.covered[s]) add(sub.material[s], 0.25f);
  } else if (grid_.mask[i]) {
    add(grid_.material[i], 1.0f);
  }
  return a;
}

float SensorModel::apply(float radiance, Rng& rng) const {
  double v = exposure * radiance;
  // Shot (Poisson, variance v / fullWell) and read noise together: one Gaussian of the summed variance.
  const double variance = (fullWell > 0 && v > 0 ? v / fullWell : 0.0) + readNoise * readNoise;
  if (variance > 0) v += std::sqrt(variance) * rng.normal();
  if (saturate) v = std::clamp(v, 0.0, 1.0);
  if (bits > 0) {
    const double levels = std::ldexp(1.0, bits) - 1;
    v = std::round(v * levels) / levels;
  }
  return static_cast<float>(v);
}

RenderedImages renderAll(const SurfaceGrid& grid, const LightSet& lights, const RenderOptions& options, int channels,
                         float ambient, int threads) {
  RenderedImages out;
  out.width = grid.width, out.height = grid.height, out.channels = channels;
  const size_t nl = lights.size(), plane = static_cast<size_t>(grid.width) * grid.height;
  out.values.assign(nl * plane * channels, 0.0f);
  double meanIntensity = 0;
  for (const auto& in : lights.intensities) meanIntensity += (in[0] + in[1] + in[2]) / 3.0;
  meanIntensity /= std::max<size_t>(1, nl);
  if (threads <= 0) threads = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  std::vector<int> all(nl);
  for (size_t j = 0; j < nl; ++j) all[j] = static_cast<int>(j);
  // Rows are dealt out round-robin; every pixel's value is a pure function of the scene.
  auto work = [&](int t) {
    SceneRenderer renderer(grid, lights.directions, options, channels);
    std::vector<float> buf(nl * channels);
    for (int row = t; row < grid.height; row += threads) {
      for (int col = 0; col < grid.width; ++col) {
        renderer.shadePixel(row, col, all.data(), static_cast<int>(nl), buf.data());
        const auto amb = renderer.ambientAlbedo(row, col);
        const size_t p = grid.index(row, col);
        for (size_t j = 0; j < nl; ++j)
          for (int c = 0; c < channels; ++c)
            out.values[(j * plane + p) * channels + c] =
                lights.intensities[j][c] * buf[j * channels + c] + ambient * static_cast<float>(meanIntensity) * amb[c];
      }
    }
  };
  // A worker's exception (e.g. a scene too large) is rethrown here, after every thread has ended.
  std::vector<std::exception_ptr> errors(threads);
  auto guarded = [&](int t) {
    try {
      work(t);
    } catch (...) {
      errors[t] = std::current_exception();
    }
  };
  std::vector<std::thread> pool;
  for (int t = 1; t < threads; ++t) pool.emplace_back(guarded, t);
  guarded(0);
  for (auto& th : pool) th.join();
  for (const auto& e : errors)
    if (e) std::rethrow_exception(e);
  return out;
}

void applySensor(RenderedImages& images, const SensorModel& sensor, uint64_t seed) {
  const size_t plane = static_cast<size_t>(images.width) * images.height;
  const size_t nl = images.values.size() / (plane * images.channels);
  for (size_t j = 0; j < nl; ++j) {
    for (size_t p = 0; p < plane; ++p) {
      Rng rng(hashSeed(seed, j, p));
      for (int c = 0; c < images.channels; ++c) {
        float& v = images.values[(j * plane + p) * images.channels + c];
        v = sensor.apply(v, rng);
      }
    }
  }
}

double exposureForQuantile(const RenderedImages& images, const std::vector<uint8_t>& mask, double quantile, double level) {
  const size_t plane = static_cast<size_t>(images.width) * images.height;
  const size_t nl = images.values.size() / (plane * images.channels);
  std::vector<float> vals;
  const size_t stride = std::max<size_t>(1, nl * plane / 2000000);  // at most ~2M values
  for (size_t j = 0; j < nl; ++j)
    for (size_t p = 0; p < plane; p += 1)
      if (mask[p] && ((j * plane + p) % stride == 0))
        for (int c = 0; c < images.channels; ++c) vals.push_back(images.values[(j * plane + p) * images.channels + c]);
  if (vals.empty()) return 1;
  const size_t k = std::min(vals.size() - 1, static_cast<size_t>(quantile * (vals.size() - 1)));
  std::nth_element(vals.begin(), vals.begin() + k, vals.end());
  return vals[k] > 0 ? level / vals[k] : 1;
}

}  // namespace clps::render
