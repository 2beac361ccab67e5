#include "clps/ps/classical.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <numeric>
#include <thread>

#include "clps/runtime/error.hpp"

namespace clps::ps {
namespace {

// Runs fn(row) for every row on all hardware threads.
template <typename Fn>
void forEachRow(int height, Fn fn) {
  const int threads = std::max(1, std::min<int>(static_cast<int>(std::thread::hardware_concurrency()), height));
  std::vector<std::thread> pool;
  for (int t = 0; t < threads; ++t)
    pool.emplace_back([&, t] {
      for (int r = t; r < height; r += threads) fn(r);
    });
  for (auto& th : pool) th.join();
}

// 3x3 systems in plain doubles (Eigen's AVX-512 paths trip GCC 12's -Wmaybe-uninitialized).
using Mat3 = std::array<std::array<double, 3>, 3>;
using Vec3 = std::array<double, 3>;

void storeNormal(const Vec3& b, float* out) {
  const double len = std::sqrt(b[0] * b[0] + b[1] * b[1] + b[2] * b[2]);
  if (!(len > 0) || !std::isfinite(len)) return;  // left zero: no answer
  for (int k = 0; k < 3; ++k) out[k] = static_cast<float>(b[k] / len);
}

double determinant(const Mat3& a) {
  return a[0][0] * (a[1][1] * a[2][2] - a[1][2] * a[2][1]) - a[0][1] * (a[1][0] * a[2][2] - a[1][2] * a[2][0]) +
         a[0][2] * (a[1][0] * a[2][1] - a[1][1] * a[2][0]);
}

// Inverse by cofactors; false when (nearly) singular relative to the matrix's scale.
bool invert(const Mat3& a, Mat3& inv) {
  const double det = determinant(a);
  double scale = 0;
  for (const auto& row : a)
    for (double v : row) scale = std::max(scale, std::fabs(v));
  if (!(std::fabs(det) > 1e-10 * scale * scale * scale)) return false;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) {
      const int i1 = (j + 1) % 3, i2 = (j + 2) % 3, j1 = (i + 1) % 3, j2 = (i + 2) % 3;
      inv[i][j] = (a[i1][j1] * a[i2][j2] - a[i1][j2] * a[i2][j1]) / det;
    }
  return true;
}

// Solves the 3x3 normal equations of the selected lights; returns false when degenerate.
bool solveNormalEquations(const Mat3& A, const Vec3& rhs, Vec3& b) {
  Mat3 inv;
  if (!invert(A, inv)) return false;
  for (int i = 0; i < 3; ++i) b[i] = inv[i][0] * rhs[0] + inv[i][1] * rhs[1] + inv[i][2] * rhs[2];
  return std::isfinite(b[0]) && std::isfinite(b[1]) && std::isfinite(b[2]);
}

// The normal-equation matrix sum l l^T of the given lights.
void accumulate(Mat3& A, Vec3& rhs, const float* l, double value) {
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) A[i][j] += double(l[i]) * l[j];
    rhs[i] += l[i] * value;
  }
}

// (L^T L)^-1 of all the lights; refuses fewer than 3 lights or coplanar ones (no solver can then
// tell the normals apart: the robust solver's subsets of them would all be singular too).
Mat3 allLightsInverse(const PhotometricData& data, const std::string& solver) {
  const int n = data.numLights();
  if (n < 3) throw Error(data.name + ": " + solver + " needs at least 3 lights, have " + std::to_string(n));
  Mat3 LtL{};
  Vec3 unused{};
  for (int j = 0; j < n; ++j) accumulate(LtL, unused, &data.lights[3 * j], 0.0);
  Mat3 inv;
  if (!invert(LtL, inv)) throw Error(data.name + ": the light directions are coplanar (rank < 3)");
  return inv;
}

}  // namespace

std::vector<float> solveLeastSquares(const PhotometricData& data) {
  data.checkConsistent();
  const int n = data.numLights();
  const Mat3 inv = allLightsInverse(data, "least squares");
  std::vector<double> P(3 * static_cast<size_t>(n));  // [n][3]: (L^T L)^-1 L^T, column j per light
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < 3; ++i)
      P[3 * j + i] = inv[i][0] * data.lights[3 * j] + inv[i][1] * data.lights[3 * j + 1] + inv[i][2] * data.lights[3 * j + 2];
  std::vector<float> normals(3 * data.pixels(), 0.0f);
  const size_t plane = data.pixels();
  forEachRow(data.height, [&](int r) {
    for (int c = 0; c < data.width; ++c) {
      if (!data.inMask(r, c)) continue;
      const size_t p = static_cast<size_t>(r) * data.width + c;
      Vec3 b{};
      for (int j = 0; j < n; ++j) {
        const double v = data.images[j * plane + p];
        for (int i = 0; i < 3; ++i) b[i] += P[3 * j + i] * v;
      }
      storeNormal(b, &normals[3 * p]);
    }
  });
  return normals;
}

std::vector<float> solveRobust(const PhotometricData& data, const RobustOptions& options) {
  data.checkConsistent();
  const int n = data.numLights();
  allLightsInverse(data, "the robust solver");
  if (options.dropDarkest < 0 || options.dropBrightest < 0 || options.dropDarkest + options.dropBrightest >= 1)
    throw Error("robust solver: the dropped fractions must be >= 0 and sum to less than 1");
  int lo = static_cast<int>(std::floor(options.dropDarkest * n));
  int hi = n - static_cast<int>(std::floor(options.dropBrightest * n));
  if (hi - lo < 3) lo = 0, hi = n;  // too few lights to discard any
  std::vector<float> normals(3 * data.pixels(), 0.0f);
  const size_t plane = data.pixels();
  forEachRow(data.height, [&](int r) {
    std::vector<int> order(n);
    std::vector<float> values(n);
    for (int c = 0; c < data.width; ++c) {
      if (!data.inMask(r, c)) continue;
      const size_t p = static_cast<size_t>(r) * data.width + c;
      for (int j = 0; j < n; ++j) values[j] = data.images[j * plane + p];
      std::iota(order.begin(), order.end(), 0);
      // Rank by value; ties broken by light index so the result does not depend on the sort.
      std::sort(order.begin(), order.end(), [&](int a, int b) { return values[a] < values[b] || (values[a] == values[b] && a < b); });
      Mat3 A{};
      Vec3 rhs{};
      for (int t = lo; t < hi; ++t) accumulate(A, rhs, &data.lights[3 * order[t]], values[order[t]]);
      Vec3 b;
      if (solveNormalEquations(A, rhs, b)) storeNormal(b, &normals[3 * p]);
    }
  });
  return normals;
}

std::vector<float> albedoFromNormals(const PhotometricData& data, const std::vector<float>& normals) {
  const size_t plane = data.pixels();
  if (normals.size() != 3 * plane) throw Error("albedoFromNormals: the normals do not match " + data.name);
  std::vector<float> albedo(plane, 0.0f);
  for (size_t p = 0; p < plane; ++p) {
    if (!data.mask[p]) continue;
    double num = 0, den = 0;
    for (int j = 0; j < data.numLights(); ++j) {
      const double c = normals[3 * p] * data.lights[3 * j] + normals[3 * p + 1] * data.lights[3 * j + 1] +
                       normals[3 * p + 2] * data.lights[3 * j + 2];
      if (c <= 0.1) continue;
      num += data.images[j * plane + p] * c, den += c * c;
    }
    if (den > 0) albedo[p] = static_cast<float>(num / den);
  }
  return albedo;
}

}  // namespace clps::ps
