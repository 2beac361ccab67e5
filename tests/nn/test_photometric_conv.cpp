// The photometric convolution (3x3 'same' over the observation-map axes) on the device against its
// scalar reference, and the reference's backward against central finite differences.
// CLPS_TEST_LABEL_DEVICE
#include <gtest/gtest.h>

#include <vector>

#include "clps/nn/photometric_conv.hpp"
#include "support/harness.hpp"

using namespace clps;
using clps::nn::PhotometricConv;
using clps::nn::PhotometricConvShape;
using clps::testing::CanaryBuffer;
using clps::testing::compareNear;
using clps::testing::kBackwardTol;
using clps::testing::kForwardTol;
using clps::testing::testContext;
using clps::testing::TestRng;

namespace {

std::vector<double> toDouble(const std::vector<float>& v) { return {v.begin(), v.end()}; }

std::string describe(const PhotometricConvShape& s) {
  return "n=" + std::to_string(s.n) + " b=" + std::to_string(s.bh) + "x" + std::to_string(s.bw) +
         " w=" + std::to_string(s.w) + " cin=" + std::to_string(s.cin) + " cout=" + std::to_string(s.cout);
}

// Runs the three passes at batch `n` of a PhotometricConv built for `built` and compares each
// with the reference; every output buffer carries a canary.
void checkAgainstReference(const PhotometricConvShape& built, int n) {
  SCOPED_TRACE(describe(built) + " called with n=" + std::to_string(n));
  auto& ctx = testContext();
  TestRng rng;
  PhotometricConv conv(ctx, built);
  PhotometricConvShape s = built;
  s.n = n;
  const auto x = rng.uniformVector(s.inputCount());
  const auto w = rng.uniformVector(s.weightCount());
  const auto dy = rng.uniformVector(s.outputCount());
  CanaryBuffer bx(ctx, s.inputCount()), bw(ctx, s.weightCount()), bdy(ctx, s.outputCount());
  bx.write(x);
  bw.write(w);
  bdy.write(dy);

  CanaryBuffer by(ctx, s.outputCount()), bdx(ctx, s.inputCount()), bdw(ctx, s.weightCount());
  conv.forward(bx, bw, by.buffer(), n);
  conv.backwardData(bdy, bw, bdx.buffer(), n);
  conv.backwardWeights(bx, bdy, bdw.buffer(), n);
  ctx.finish();

  EXPECT_TRUE(compareNear("forward", by.read(), nn::ref::photometricConvForward(s, toDouble(x), toDouble(w)), kForwardTol));
  EXPECT_TRUE(compareNear("backwardData", bdx.read(),
                          nn::ref::photometricConvBackwardData(s, toDouble(dy), toDouble(w)), kBackwardTol));
  EXPECT_TRUE(compareNear("backwardWeights", bdw.read(),
                          nn::ref::photometricConvBackwardWeights(s, toDouble(x), toDouble(dy)), kBackwardTol));
  EXPECT_TRUE(by.canaryIntact("forward y"));
  EXPECT_TRUE(bdx.canaryIntact("backwardData dx"));
  EXPECT_TRUE(bdw.canaryIntact("backwardWeights dw"));
  // Inputs are read-only.
  EXPECT_TRUE(bx.canaryIntact("x"));
  EXPECT_TRUE(bdy.canaryIntact("dy"));
  EXPECT_EQ(bx.read(), x);
}

}  // namespace

// conv1_obs: Cin = 1, odd map widths, batch 1 (widths not multiples of the cells per work-item).
TEST(PhotometricConv, FirstLayerShapesMatchReference) {
  for (int w : {7, 9, 13}) checkAgainstReference({1, 1, 1, w, 1, 16}, 1);
  checkAgainstReference({2, 3, 3, 9, 1, 16}, 2);
}

// conv2_obs: 16 -> 16, including the model's map width (interior and edge blocks).
TEST(PhotometricConv, SixteenChannelShapesMatchReference) {
  checkAgainstReference({1, 3, 3, 7, 16, 16}, 1);
  // The model's w = 48; 24 on the simulator (Oclgrind): still interior and edge blocks.
  checkAgainstReference({2, 1, 2, clps::testing::onSimulator() ? 24 : 48, 16, 16}, 2);
}

// Channel counts that are not multiples of any vector width, non-square spatial extents.
TEST(PhotometricConv, OddChannelCountsMatchReference) {
  checkAgainstReference({1, 4, 6, 7, 3, 5}, 1);
  checkAgainstReference({2, 2, 1, 9, 5, 3}, 2);
  checkAgainstReference({1, 1, 1, 13, 17, 17}, 1);
  checkAgainstReference({1, 1, 2, 9, 16, 1}, 1);  // the transposed problem of conv1_obs
}

// Built for a batch of 3, called with 1 and 2: smaller batches must not touch the rest.
TEST(PhotometricConv, SmallerBatchThanBuilt) {
  checkAgainstReference({3, 2, 2, 9, 16, 16}, 1);
  checkAgainstReference({3, 2, 2, 9, 16, 16}, 2);
}

// The reference backward against central finite differences of L = <conv(x, w), g> in double.
TEST(PhotometricConvReference, BackwardMatchesFiniteDifferences) {
  TestRng rng;
  const PhotometricConvShape s{1, 1, 2, 4, 2, 3};
  std::vector<double> x = toDouble(rng.uniformVector(s.inputCount()));
  std::vector<double> w = toDouble(rng.uniformVector(s.weightCount()));
  const std::vector<double> g = toDouble(rng.uniformVector(s.outputCount()));
  auto loss = [&] {
    const auto y = nn::ref::photometricConvForward(s, x, w);
    double l = 0;
    for (size_t i = 0; i < y.size(); ++i) l += y[i] * g[i];
    return l;
  };
  const auto dx = nn::ref::photometricConvBackwardData(s, g, w);
  const auto dw = nn::ref::photometricConvBackwardWeights(s, x, g);
  const double eps = 1e-4;
  auto fd = [&](std::vector<double>& p, size_t i) {
    const double keep = p[i];
    p[i] = keep + eps;
    const double up = loss();
    p[i] = keep - eps;
    const double down = loss();
    p[i] = keep;
    return (up - down) / (2 * eps);
  };
  for (size_t i = 0; i < x.size(); ++i) EXPECT_NEAR(dx[i], fd(x, i), 1e-8) << "dx[" << i << "]";
  for (size_t i = 0; i < w.size(); ++i) EXPECT_NEAR(dw[i], fd(w, i), 1e-8) << "dw[" << i << "]";
}

TEST(PhotometricConv, BadShapesAndBuffersAreClearErrors) {
  auto& ctx = testContext();
  EXPECT_THROW(PhotometricConv(ctx, {0, 1, 1, 8, 1, 16}), clps::Error);
  EXPECT_THROW(PhotometricConv(ctx, {1, 1, 1, 8, 0, 16}), clps::Error);
  const PhotometricConvShape s{2, 1, 1, 8, 1, 16};
  PhotometricConv conv(ctx, s);
  cl::Buffer x(ctx, s.inputCount() * 4), w(ctx, s.weightCount() * 4), y(ctx, s.outputCount() * 4);
  cl::Buffer small(ctx, 16);
  EXPECT_THROW(conv.forward(x, w, y, 3), clps::Error);      // batch larger than built
  EXPECT_THROW(conv.forward(x, w, small), clps::Error);     // output too small
  EXPECT_THROW(conv.backwardWeights(x, y, small), clps::Error);
  try {
    conv.forward(small, w, y);
    FAIL() << "a too small input was accepted";
  } catch (const clps::Error& e) {
    EXPECT_NE(std::string(e.what()).find("buffer x"), std::string::npos) << e.what();
  }
}
