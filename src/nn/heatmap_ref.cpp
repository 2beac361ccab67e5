// Scalar references (double) of the heat-map target, loss and decoding: plain loops, the
// definitions the device kernels are tested against (declared in include/clps/nn/heatmap.hpp).
#include "clps/nn/heatmap.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <string>
#include <vector>

#include "clps/runtime/error.hpp"

namespace clps::nn {
namespace ref {

std::array<double, 2> normalToCell(const std::array<double, 3>& n, int w) {
  return {(n[0] + 1) * (w - 1) / 2.0, (n[1] + 1) * (w - 1) / 2.0};
}

std::vector<double> heatmapTarget(const std::vector<double>& normals, int n, int w, HeatmapSettings s) {
  std::vector<double> t(static_cast<size_t>(n) * w * w);
  const double sigma = s.sigma, peak = s.scale / (2 * M_PI * sigma * sigma);
  for (int k = 0; k < n; ++k) {
    const auto [u, v] = normalToCell({normals[3 * k], normals[3 * k + 1], normals[3 * k + 2]}, w);
    for (int y = 0; y < w; ++y)
      for (int x = 0; x < w; ++x)
        t[(static_cast<size_t>(k) * w + y) * w + x] =
            peak * std::exp(-((x - u) * (x - u) + (y - v) * (y - v)) / (2 * sigma * sigma));
  }
  return t;
}

double heatmapLoss(const std::vector<double>& pred, const std::vector<double>& normals, int n, int w,
                   std::vector<double>* grad, HeatmapSettings s) {
  const auto t = heatmapTarget(normals, n, w, s);
  const double count = static_cast<double>(t.size());
  if (grad) grad->resize(t.size());
  double sum = 0;
  for (size_t i = 0; i < t.size(); ++i) {
    const double d = pred[i] - t[i];
    sum += d * d;
    if (grad) (*grad)[i] = 2 * d / count;
  }
  return sum / count;
}

std::array<double, 3> decodeHeatmap(const double* map, int w, HeatmapDecoding decoding) {
  int best = 0;
  bool finite = true;
  double lowest = map[0];
  for (int i = 0; i < w * w; ++i) {
    finite &= std::isfinite(map[i]);
    lowest = std::min(lowest, map[i]);
    if (map[i] > map[best]) best = i;
  }
  if (!finite) return {NAN, NAN, NAN};
  if (!(map[best] > lowest)) return {0, 0, 0};  // flat: no peak, no answer
  const int by = best / w, bx = best % w;
  auto reflect = [w](int p) {
    if (p < 0) p = -p;
    if (p > w - 1) p = 2 * (w - 1) - p;
    return p;
  };
  double mass = 0, mu = 0, mv = 0;
  std::array<double, 3> colSum{}, rowSum{};  // central column / row sums at offsets -1, 0, 1
  for (int dy = -2; dy <= 2; ++dy)
    for (int dx = -2; dx <= 2; ++dx) {
      const double value = std::max(map[reflect(by + dy) * w + reflect(bx + dx)], 0.0);
      mass += value;
      mu += value * (bx + dx);
      mv += value * (by + dy);
      if (std::abs(dx) <= 1) colSum[dx + 1] += value;
      if (std::abs(dy) <= 1) rowSum[dy + 1] += value;
    }
  double u = mass > 0 ? mu / mass : bx, v = mass > 0 ? mv / mass : by;
  if (decoding == HeatmapDecoding::LogParabola) {
    auto vertex = [](const std::array<double, 3>& m, double fallback) {
      if (!(m[0] > 0 && m[1] > 0 && m[2] > 0)) return fallback;
      const double l = std::log(m[0]), c = std::log(m[1]), r = std::log(m[2]), den = l - 2 * c + r;
      if (!(den < 0)) return fallback;
      return std::clamp(0.5 * (l - r) / den, -1.0, 1.0);
    };
    if (bx > 0 && bx < w - 1) u = bx + vertex(colSum, u - bx);
    if (by > 0 && by < w - 1) v = by + vertex(rowSum, v - by);
  }
  const double nx = 2 * u / (w - 1) - 1, ny = 2 * v / (w - 1) - 1;
  const double nz = std::sqrt(std::max(0.0, 1 - nx * nx - ny * ny));
  const double norm = std::sqrt(nx * nx + ny * ny + nz * nz);
  return {nx / norm, ny / norm, nz / norm};
}

}  // namespace ref

}  // namespace clps::nn
