// The heat-map head (kernels/heatmap_loss.cl): the Gaussian target built on the device, the MSE
// loss reduced on the device and its gradient, the decoder; against their references, the
// reference gradient against finite differences, and target -> decode round trips.
// CLPS_TEST_LABEL_DEVICE
#include <algorithm>
#include <cmath>
#include <iostream>

#include "clps/nn/heatmap.hpp"
#include "support/ops.hpp"
#include "support/harness.hpp"

using namespace clps;
using namespace clps::nn;
using namespace clps::testing;

namespace {

// Random unit normals with n_z > 0 (the visible hemisphere), [n][3].
std::vector<float> randomNormals(TestRng& rng, int n, double maxTiltDeg = 89.0) {
  std::vector<float> out;
  while (static_cast<int>(out.size()) < 3 * n) {
    const double x = rng.uniform(), y = rng.uniform(), r2 = x * x + y * y;
    if (r2 >= 1 || std::acos(std::sqrt(1 - r2)) > maxTiltDeg * M_PI / 180) continue;
    out.insert(out.end(), {static_cast<float>(x), static_cast<float>(y), static_cast<float>(std::sqrt(1 - r2))});
  }
  return out;
}

double angleDeg(const std::array<double, 3>& a, const float* b) {
  const double dot = a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
  const double nb = std::sqrt(double(b[0]) * b[0] + double(b[1]) * b[1] + double(b[2]) * b[2]);
  return std::acos(std::min(1.0, dot / nb)) * 180 / M_PI;
}

}  // namespace

TEST(HeatmapLoss, TargetMatchesReference) {
  auto& ctx = testContext();
  TestRng rng;
  for (auto [n, w] : {std::pair{1, 48}, {3, 8}, {2, 13}}) {
    const auto normals = randomNormals(rng, n);
    HeatmapLoss loss(ctx, n, w);
    cl::Buffer dn = upload(ctx, normals);
    CanaryBuffer t(ctx, static_cast<size_t>(n) * w * w);
    loss.target(dn, t.buffer());
    EXPECT_TRUE(compareNear("heat-map target", t.read(), ref::heatmapTarget(toDouble(normals), n, w), kForwardTol));
    EXPECT_TRUE(t.canaryIntact("heat-map target"));
  }
  // Peak value: 100 / (2 pi sigma^2) = 3.979 at a normal that falls on a cell centre.
  const auto t = ref::heatmapTarget({0, 0, 1}, 1, 49);
  EXPECT_NEAR(t[24 * 49 + 24], 100 / (8 * M_PI), 1e-12);
}

TEST(HeatmapLoss, LossAndGradientMatchReference) {
  auto& ctx = testContext();
  TestRng rng;
  for (auto [n, w] : {std::pair{1, 8}, {3, 8}, {5, 13}, {64, 48}, {7, 48}}) {
    SCOPED_TRACE("n " + std::to_string(n) + " w " + std::to_string(w));
    const size_t cells = static_cast<size_t>(n) * w * w;
    const auto normals = randomNormals(rng, n);
    const auto pred = rng.uniformVector(cells, -1.0f, 4.0f);
    HeatmapLoss loss(ctx, n, w);
    cl::Buffer dp = upload(ctx, pred), dn = upload(ctx, normals);
    CanaryBuffer grad(ctx, cells);
    loss.forwardBackward(dp, dn, grad.buffer());
    std::vector<double> gradRef;
    const double lossRef = ref::heatmapLoss(toDouble(pred), toDouble(normals), n, w, &gradRef);
    EXPECT_TRUE(compareNear("heat-map loss", {loss.readLoss()}, std::vector<double>{lossRef}, kForwardTol));
    EXPECT_TRUE(compareNear("heat-map loss gradient", grad.read(), gradRef, kBackwardTol));
    EXPECT_TRUE(grad.canaryIntact("heat-map gradient"));
  }
}

TEST(HeatmapLoss, LossIsZeroAtTheTarget) {
  auto& ctx = testContext();
  TestRng rng;
  const int n = 4, w = 16;
  const auto normals = randomNormals(rng, n);
  HeatmapLoss loss(ctx, n, w);
  cl::Buffer dn = upload(ctx, normals), t(ctx, n * w * w * 4), grad(ctx, n * w * w * 4);
  loss.target(dn, t);
  loss.forwardBackward(t, dn, grad);
  EXPECT_LT(loss.readLoss(), 1e-10f);  // the same formula in both kernels, up to FMA contraction
}

TEST(HeatmapLoss, ReferenceGradientMatchesFiniteDifferences) {
  TestRng rng;
  const int n = 2, w = 6;
  const auto normals = toDouble(randomNormals(rng, n));
  const auto pred = toDouble(rng.uniformVector(n * w * w, -1, 4));
  std::vector<double> grad;
  ref::heatmapLoss(pred, normals, n, w, &grad);
  const auto fd = finiteDifferenceGradient([&](const std::vector<double>& p) { return ref::heatmapLoss(p, normals, n, w); },
                                           pred, 1e-4);
  EXPECT_TRUE(compareNear("heat-map loss gradient vs finite differences", toFloat(grad), fd, {1e-9, 1e-6}));
}

TEST(HeatmapDecoder, DeviceMatchesReference) {
  auto& ctx = testContext();
  TestRng rng;
  for (auto [n, w] : {std::pair{1, 8}, {9, 48}, {4, 5}}) {
    SCOPED_TRACE("n " + std::to_string(n) + " w " + std::to_string(w));
    // Noisy targets: a clear peak, noise (including negative values) around it.
    const auto normals = randomNormals(rng, n);
    auto maps = ref::heatmapTarget(toDouble(normals), n, w);
    for (auto& v : maps) v += rng.uniform(-0.3f, 0.3f);
    const auto mapsF = toFloat(maps);
    cl::Buffer dm = upload(ctx, mapsF);
    for (const HeatmapDecoding decoding : {HeatmapDecoding::CentreOfMass, HeatmapDecoding::LogParabola}) {
      SCOPED_TRACE(decodingName(decoding));
      CanaryBuffer out(ctx, 3 * n);
      HeatmapDecoder decoder(ctx, n, w, decoding);
      decoder.decode(dm, out.buffer());
      std::vector<double> want;
      for (int k = 0; k < n; ++k) {
        const auto d = ref::decodeHeatmap(toDouble(mapsF).data() + static_cast<size_t>(k) * w * w, w, decoding);
        want.insert(want.end(), d.begin(), d.end());
      }
      EXPECT_TRUE(compareNear("decoded normals", out.read(), want, kForwardTol));
      EXPECT_TRUE(out.canaryIntact("decoded normals"));
    }
  }
}

// The log-parabola decoding inverts the exact target (its column and row sums are sampled
// Gaussians) away from the border, where the centre of mass is biased by up to 0.29 cells; and
// it falls back to the centre of mass where a sum is not positive (here: a single-cell peak).
TEST(HeatmapDecoder, LogParabolaInvertsTheTargetAndFallsBack) {
  TestRng rng;
  for (const int w : {32, 48}) {
    const int n = 1000;
    const auto normals = randomNormals(rng, n, 60);
    const auto maps = ref::heatmapTarget(toDouble(normals), n, w);
    double worstLp = 0, meanLp = 0, meanCom = 0;
    for (int k = 0; k < n; ++k) {
      const double* m = maps.data() + static_cast<size_t>(k) * w * w;
      const double e = angleDeg(ref::decodeHeatmap(m, w, HeatmapDecoding::LogParabola), &normals[3 * k]);
      worstLp = std::max(worstLp, e);
      meanLp += e / n;
      meanCom += angleDeg(ref::decodeHeatmap(m, w), &normals[3 * k]) / n;
    }
    std::cerr << "w " << w << ", tilt <= 60 deg: log-parabola worst " << worstLp << " mean " << meanLp
              << " deg; centre of mass mean " << meanCom << " deg\n";
    EXPECT_LT(worstLp, 1e-3) << "w " << w;
    EXPECT_GT(meanCom, 0.3) << "w " << w;  // the bias the log-parabola removes
  }
  const int w = 8;
  std::vector<double> spike(w * w, 0.0);
  spike[3 * w + 4] = 1.0;  // neighbours 0: no logarithm, the centre of mass (the cell itself)
  const auto a = ref::decodeHeatmap(spike.data(), w, HeatmapDecoding::LogParabola);
  const auto b = ref::decodeHeatmap(spike.data(), w);
  for (int i = 0; i < 3; ++i) EXPECT_DOUBLE_EQ(a[i], b[i]);
  EXPECT_EQ(parseDecoding("log-parabola"), HeatmapDecoding::LogParabola);
  EXPECT_EQ(parseDecoding("com"), HeatmapDecoding::CentreOfMass);
  EXPECT_THROW(parseDecoding("gauss"), clps::Error);
}

// The decoder approximately inverts the target. It is biased: the 5x5 centre of mass of a
// sigma = 2 Gaussian whose centre lies d cells from the argmax cell is about 0.4 d (d = 0.5 gives
// 0.21), up to 0.29 cells short per axis, i.e. up to about 1 degree at the map centre, growing as
// 1/cos(tilt) (n_z = sqrt(1 - r^2) amplifies errors in r), and more near the border where the
// reflected window mirrors a truncated Gaussian. This is the decoder of docs/method.md as
// specified. Measured over 2000 random normals, w = 48 (worst / mean, degrees): tilt <= 30:
// 1.11 / 0.56; <= 60: 1.79 / 0.65; <= 75: 5.89 / 0.72; the argmax cell alone: mean 0.96 / 1.11 /
// 1.21. The bounds below are these with a margin (the analytic worst case grows as 1/cos(tilt)).
TEST(HeatmapDecoder, TargetDecodesBackToItsNormalWithTheKnownBias) {
  TestRng rng;
  const int w = 48, n = 2000;
  struct Band {
    double maxTilt, worstBound;
  };
  for (const Band band : {Band{30, 1.5}, Band{60, 2.5}, Band{75, 8.0}}) {
    const auto normals = randomNormals(rng, n, band.maxTilt);
    const auto maps = ref::heatmapTarget(toDouble(normals), n, w);
    double worst = 0, meanCom = 0, meanArgmax = 0;
    for (int k = 0; k < n; ++k) {
      const double* m = maps.data() + static_cast<size_t>(k) * w * w;
      const double e = angleDeg(ref::decodeHeatmap(m, w), &normals[3 * k]);
      worst = std::max(worst, e);
      meanCom += e / n;
      // The argmax cell alone, for comparison: the centre of mass must do better on average.
      const int best = static_cast<int>(std::max_element(m, m + w * w) - m);
      const double nx = 2.0 * (best % w) / (w - 1) - 1, ny = 2.0 * (best / w) / (w - 1) - 1;
      const double nz = std::sqrt(std::max(0.0, 1 - nx * nx - ny * ny)), len = std::sqrt(nx * nx + ny * ny + nz * nz);
      meanArgmax += angleDeg({nx / len, ny / len, nz / len}, &normals[3 * k]) / n;
    }
    std::cerr << "target -> decode, tilt <= " << band.maxTilt << " deg: worst " << worst << " deg, mean " << meanCom
              << " deg (argmax cell alone: mean " << meanArgmax << " deg)\n";
    EXPECT_LT(worst, band.worstBound) << "tilt up to " << band.maxTilt;
    EXPECT_LT(meanCom, 0.8 * meanArgmax) << "tilt up to " << band.maxTilt;
  }
  // A normal on a cell centre decodes exactly (symmetric window).
  const float up[3] = {0, 0, 1};
  EXPECT_LT(angleDeg(ref::decodeHeatmap(ref::heatmapTarget({0, 0, 1}, 1, 49).data(), 49), up), 1e-6);
}

TEST(HeatmapDecoder, ReflectionAtTheBorderKeepsAPeakOnTheBorderCell) {
  // A peak on column 0: the mirrored values balance, so u is exactly 0 (n_x = -1, n_z = 0).
  const int w = 8;
  std::vector<double> map(w * w, 0.0);
  map[3 * w + 0] = 4;
  map[3 * w + 1] = 2;
  map[2 * w + 0] = map[4 * w + 0] = 1;
  const auto n = ref::decodeHeatmap(map.data(), w);
  EXPECT_NEAR(n[0], -1.0 / std::sqrt(1 + std::pow(2 * 3.0 / (w - 1) - 1, 2)), 1e-12);
  EXPECT_NEAR(n[2], 0.0, 1e-12);
}

// A flat heat-map (broken weights; every cell equal) decoded to the corner
// cell's normal (-0.707, -0.707, 0) and a NaN one likewise, silently. Now a flat map gives zero
// ("no answer") and a non-finite one NaN, on the device as in the reference.
TEST(HeatmapDecoder, FlatAndNonFiniteMapsGiveNoCornerNormal) {
  auto& ctx = testContext();
  const int w = 8, n = 4;
  std::vector<float> maps(static_cast<size_t>(n) * w * w, 0.0f);  // map 0: all zero
  std::fill(maps.begin() + w * w, maps.begin() + 2 * w * w, 3.5f);  // map 1: flat at 3.5
  maps[2 * w * w + 17] = NAN;                                       // map 2: one NaN
  maps[3 * w * w + 5] = INFINITY;                                   // map 3: one infinity
  cl::Buffer dm = upload(ctx, maps);
  for (const HeatmapDecoding decoding : {HeatmapDecoding::CentreOfMass, HeatmapDecoding::LogParabola}) {
    SCOPED_TRACE(decodingName(decoding));
    CanaryBuffer out(ctx, 3 * n);
    HeatmapDecoder(ctx, n, w, decoding).decode(dm, out.buffer());
    const auto got = out.read();
    for (int k = 0; k < n; ++k) {
      const auto r = ref::decodeHeatmap(toDouble(maps).data() + static_cast<size_t>(k) * w * w, w, decoding);
      for (int c = 0; c < 3; ++c) {
        if (k < 2) {
          EXPECT_EQ(got[3 * k + c], 0.0f) << "map " << k;
          EXPECT_EQ(r[c], 0.0) << "map " << k;
        } else {
          EXPECT_TRUE(std::isnan(got[3 * k + c])) << "map " << k;
          EXPECT_TRUE(std::isnan(r[c])) << "map " << k;
        }
      }
    }
    EXPECT_TRUE(out.canaryIntact("decoded normals"));
  }
}
