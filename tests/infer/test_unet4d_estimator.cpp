// Normal estimation with the network: the fully-convolutional tiled path against the per-patch
// definition, at rotations where both are exact (multiples of 90 degrees), on a small model.
// CLPS_TEST_LABEL_DEVICE
#include <cmath>

#include "clps/infer/unet4d_estimator.hpp"
#include "support/harness.hpp"

using namespace clps;

namespace {

// A Lambertian sphere under random lights, 21 x 26 pixels, in a disk mask.
ps::PhotometricData sphereData(clps::testing::TestRng& rng) {
  ps::PhotometricData d;
  d.name = "test sphere";
  d.width = 26, d.height = 21;
  const int lights = 60;
  for (int j = 0; j < lights; ++j) {
    const double z = rng.uniform(0.3f, 1.0f), phi = rng.uniform(0.f, 6.2831853f), r = std::sqrt(1 - z * z);
    d.lights.insert(d.lights.end(), {float(r * std::cos(phi)), float(r * std::sin(phi)), float(z)});
  }
  d.mask.assign(d.pixels(), 0);
  d.normals.assign(d.pixels() * 3, 0.f);
  d.images.assign(d.pixels() * lights, 0.f);
  const double cy = 10, cx = 12.5, radius = 9;
  for (int row = 0; row < d.height; ++row)
    for (int col = 0; col < d.width; ++col) {
      const double x = (col - cx) / radius, y = -(row - cy) / radius, rr = x * x + y * y;
      if (rr >= 0.95) continue;
      const size_t p = static_cast<size_t>(row) * d.width + col;
      d.mask[p] = 1;
      const double n[3] = {x, y, std::sqrt(1 - rr)};
      for (int k = 0; k < 3; ++k) d.normals[3 * p + k] = float(n[k]);
      for (int j = 0; j < lights; ++j) {
        const float* l = &d.lights[3 * j];
        d.images[j * d.pixels() + p] = float(std::max(0.0, n[0] * l[0] + n[1] * l[1] + n[2] * l[2]));
      }
    }
  return d;
}

nn::ModelFile smallModel() {
  nn::ModelFile m;
  m.config.w = 16;
  m.config.f = 4;
  m.weights = nn::glorotUniformInit(m.config, 42);
  return m;
}

// Fraction of masked pixels whose normals differ beyond the forward tolerance. A handful may
// differ through the decoder's argmax: two heat-map cells within float rounding of each other
// (the two paths sum in different orders) pick different peaks, a property of the decoder.
double mismatchFraction(const ps::PhotometricData& d, const std::vector<float>& a, const std::vector<float>& b) {
  size_t bad = 0, total = 0;
  for (size_t p = 0; p < d.pixels(); ++p) {
    if (!d.mask[p]) continue;
    ++total;
    for (int k = 0; k < 3; ++k)
      if (std::abs(a[3 * p + k] - b[3 * p + k]) > 1e-5 + 1e-4 * std::abs(b[3 * p + k])) {
        ++bad;
        break;
      }
  }
  return double(bad) / total;
}

}  // namespace

TEST(UNet4dEstimator, FullyConvolutionalEqualsPerPatchAtMultiplesOf90Degrees) {
  auto& ctx = clps::testing::testContext();
  clps::testing::TestRng rng;
  const auto data = sphereData(rng);
  const auto model = smallModel();
  for (int rotations : {1, 4}) {
    SCOPED_TRACE("K_test = " + std::to_string(rotations));
    infer::UNet4dOptions fc, patch;
    fc.rotations = patch.rotations = rotations;
    fc.tile = 7;  // several tiles, not a multiple of the image size
    patch.perPatch = true;
    patch.batch = 37;
    const auto a = infer::UNet4dEstimator(ctx, model, fc).estimate(data);
    const auto b = infer::UNet4dEstimator(ctx, model, patch).estimate(data);
    const double mismatch = mismatchFraction(data, a, b);
    std::cerr << "[clps test] pixels differing beyond the forward tolerance: " << 100 * mismatch << "%\n";
    EXPECT_LE(mismatch, 0.01);
    for (size_t p = 0; p < data.pixels(); ++p) {
      const double len = std::sqrt(a[3 * p] * a[3 * p] + a[3 * p + 1] * a[3 * p + 1] + a[3 * p + 2] * a[3 * p + 2]);
      EXPECT_NEAR(len, data.mask[p] ? 1.0 : 0.0, 1e-5) << p;
    }
  }
}

TEST(UNet4dEstimator, TwelveRotationsGiveUnitNormalsInsideTheMask) {
  auto& ctx = clps::testing::testContext();
  clps::testing::TestRng rng;
  const auto data = sphereData(rng);
  infer::UNet4dOptions o;
  o.rotations = 12;
  o.tile = 9;
  infer::EstimateTiming timing;
  size_t lastDone = 0, lastTotal = 0;
  const auto n = infer::UNet4dEstimator(ctx, smallModel(), o)
                     .estimate(
                         data, [&](size_t done, size_t total) { lastDone = done, lastTotal = total; }, &timing);
  EXPECT_EQ(lastDone, lastTotal);
  EXPECT_GT(timing.networkPixels, 12 * 81);
  for (size_t p = 0; p < data.pixels(); ++p) {
    if (data.mask[p]) {
      EXPECT_NEAR(std::hypot(n[3 * p], n[3 * p + 1], n[3 * p + 2]), 1.0, 1e-5);
    }
  }
}

// The U-Net runs on the grid points the interpolation needs, gathered into full batches of
// tile x tile: at K_test = 1 those are the masked pixels themselves, in ceil(pixels / 49) batches.
TEST(UNet4dEstimator, UnetEvaluatesOnlyTheNeededGridPoints) {
  auto& ctx = clps::testing::testContext();
  clps::testing::TestRng rng;
  const auto data = sphereData(rng);
  infer::UNet4dOptions o;
  o.rotations = 1;
  o.tile = 7;
  infer::EstimateTiming timing;
  infer::UNet4dEstimator(ctx, smallModel(), o).estimate(data, {}, &timing);
  const long long masked = static_cast<long long>(data.maskedPixels()), batch = 49;
  EXPECT_EQ(timing.networkPixels, (masked + batch - 1) / batch * batch);
}

TEST(UNet4dEstimator, EmptyMaskIsAClearError) {
  auto& ctx = clps::testing::testContext();
  clps::testing::TestRng rng;
  auto data = sphereData(rng);
  std::fill(data.mask.begin(), data.mask.end(), 0);
  EXPECT_THROW(infer::UNet4dEstimator(ctx, smallModel()).estimate(data), clps::Error);
}

// Several ensembles in one pass (shared rotations evaluated once) equal separate runs on both
// paths; the pass evaluates the union of the angles only. (Equal to the forward tolerance, not to
// the bit: a sample's batch differs between the two, and repeated device runs of the same input
// differ in the last bit now and then, which the log-parabola decoding's logarithms amplify to
// ~1e-6; a wrong rotation in the pass would be off by 1e-2 and more.)
TEST(UNet4dEstimator, EnsemblesInOnePassEqualSeparateRuns) {
  auto& ctx = clps::testing::testContext();
  clps::testing::TestRng rng;
  const auto data = sphereData(rng);
  const auto model = smallModel();
  const std::vector<int> kTests = {3, 4, 1, 6};  // angles: 0, 60, 90, 120, 180, 240, 270, 300
  for (bool perPatch : {false, true}) {
    SCOPED_TRACE(perPatch ? "per-patch" : "fully convolutional");
    infer::UNet4dOptions o;
    o.perPatch = perPatch;
    o.tile = 8;
    infer::EstimateTiming together, alone;
    const auto all = infer::UNet4dEstimator(ctx, model, o).estimateEnsembles(data, kTests, {}, &together);
    ASSERT_EQ(all.size(), kTests.size());
    long long separateEvaluations = 0;
    for (size_t i = 0; i < kTests.size(); ++i) {
      o.rotations = kTests[i];
      const auto one = infer::UNet4dEstimator(ctx, model, o).estimate(data, {}, &alone);
      ASSERT_EQ(one.size(), all[i].size());
      for (size_t q = 0; q < one.size(); ++q)
        ASSERT_NEAR(all[i][q], one[q], 1e-5 + 1e-4 * std::abs(one[q])) << "K_test " << kTests[i] << ", element " << q;
      separateEvaluations += alone.networkPixels;
    }
    // 8 distinct angles instead of 14 evaluations.
    EXPECT_LT(together.networkPixels, separateEvaluations * 8 / 12);
  }
  EXPECT_THROW(infer::UNet4dEstimator(ctx, model).estimateEnsembles(data, {}), clps::Error);
  EXPECT_THROW(infer::UNet4dEstimator(ctx, model).estimateEnsembles(data, {4, 0}), clps::Error);
}

// A pixel stride estimates the masked pixels on the grid only, with the values of a full run
// (the patches still see every neighbour), and leaves the others zero.
TEST(UNet4dEstimator, PixelStrideEstimatesTheGridPixelsAsAFullRun) {
  auto& ctx = clps::testing::testContext();
  clps::testing::TestRng rng;
  const auto data = sphereData(rng);
  const auto model = smallModel();
  infer::UNet4dOptions o;
  o.perPatch = true;
  o.rotations = 4;
  const auto full = infer::UNet4dEstimator(ctx, model, o).estimate(data);
  o.pixelStride = 3;
  const auto strided = infer::UNet4dEstimator(ctx, model, o).estimate(data);
  size_t onGrid = 0;
  for (int r = 0; r < data.height; ++r)
    for (int c = 0; c < data.width; ++c) {
      const size_t p = static_cast<size_t>(r) * data.width + c;
      const bool estimated = data.mask[p] && infer::onPixelGrid(r, c, 3);
      onGrid += estimated;
      for (int k = 0; k < 3; ++k) {
        if (estimated)
          EXPECT_NEAR(strided[3 * p + k], full[3 * p + k], 1e-5 + 1e-4 * std::abs(full[3 * p + k])) << r << "," << c;
        else
          EXPECT_EQ(strided[3 * p + k], 0.0f) << r << "," << c;
      }
    }
  EXPECT_GT(onGrid, 20u);
  o.pixelStride = 0;
  EXPECT_THROW(infer::UNet4dEstimator(ctx, model, o), clps::Error);
}
