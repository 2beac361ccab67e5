// The fused forms of the separable 4D convolution (kernels/conv4d_fused.cl via FusedConv4d,
// FirstConv4dBackward and CombinedConv4d) on the device against the two ops' references in
// sequence (each of which is checked against finite differences in its own test).
// CLPS_TEST_LABEL_DEVICE
#include <gtest/gtest.h>

#include <vector>

#include "clps/nn/conv4d_fused.hpp"
#include "clps/nn/photometric_conv.hpp"
#include "clps/nn/spatial_conv.hpp"
#include "support/harness.hpp"
#include "support/ops.hpp"

using namespace clps;
using clps::testing::CanaryBuffer;
using clps::testing::compareNear;
using clps::testing::kBackwardTol;
using clps::testing::kForwardTol;
using clps::testing::modelMapWidth;
using clps::testing::testContext;
using clps::testing::TestRng;
using clps::testing::toDouble;

// The fused photometric + spatial forward against the two references in sequence, both paths
// (cin = 1: one 4D convolution with combined weights; else the ring of z rows): the model's first
// and second 4D convolutions, a non-square tile wider than the ring kernel's column block, odd
// channel counts (cout over one vector and under one) and map widths, w = 1.
TEST(FusedConv4d, MatchesReference) {
  auto& ctx = testContext();
  const std::vector<nn::FusedConv4dShape> shapes = {
      {1, 5, 5, 7, 1, 16, 16, true},   {2, 3, 3, 9, 16, 16, 16, true}, {1, 5, 13, 9, 1, 16, 16, true},
      {1, 4, 6, 13, 3, 5, 17, false}, {2, 3, 4, modelMapWidth(), 1, 16, 16, true}, {1, 4, 6, 13, 1, 5, 17, false},
      {2, 3, 3, 1, 1, 3, 5, true},     {1, 5, 5, modelMapWidth(), 1, 16, 16, true},
  };
  for (const auto& s : shapes) {
    SCOPED_TRACE("n=" + std::to_string(s.n) + " b=" + std::to_string(s.bh) + "x" + std::to_string(s.bw) +
                 " w=" + std::to_string(s.w) + " cin=" + std::to_string(s.cin) + " f=" + std::to_string(s.f) +
                 " cout=" + std::to_string(s.cout));
    TestRng rng;
    nn::FusedConv4d conv(ctx, s);
    const auto x = rng.uniformVector(s.photometric().inputCount());
    const auto wo = rng.uniformVector(s.photometric().weightCount());
    const auto ws = rng.uniformVector(s.spatial().weightCount());
    CanaryBuffer bx(ctx, x.size()), bwo(ctx, wo.size()), bws(ctx, ws.size()), by(ctx, s.spatial().outputCount());
    bx.write(x);
    bwo.write(wo);
    bws.write(ws);
    conv.forward(bx, bwo, bws, by.buffer());
    ctx.finish();
    EXPECT_TRUE(compareNear("fused forward", by.read(),
                            nn::ref::fusedConv4dForward(s, toDouble(x), toDouble(wo), toDouble(ws)), kForwardTol));
    EXPECT_TRUE(by.canaryIntact("fused y"));
  }
  // A smaller batch than built leaves the rest alone.
  const nn::FusedConv4dShape s{3, 5, 5, 9, 1, 16, 16, true};
  nn::FusedConv4d conv(ctx, s);
  nn::FusedConv4dShape one = s;
  one.n = 1;
  TestRng rng;
  const auto x = rng.uniformVector(s.photometric().inputCount());
  const auto wo = rng.uniformVector(s.photometric().weightCount());
  const auto ws = rng.uniformVector(s.spatial().weightCount());
  CanaryBuffer bx(ctx, x.size()), bwo(ctx, wo.size()), bws(ctx, ws.size()), by(ctx, one.spatial().outputCount());
  bx.write(x);
  bwo.write(wo);
  bws.write(ws);
  conv.forward(bx, bwo, bws, by.buffer(), 1);
  ctx.finish();
  const std::vector<double> x1(x.begin(), x.begin() + one.photometric().inputCount());
  EXPECT_TRUE(compareNear("fused forward n=1", by.read(), nn::ref::fusedConv4dForward(one, x1, toDouble(wo), toDouble(ws)),
                          kForwardTol));
  EXPECT_TRUE(by.canaryIntact("fused y n=1"));
  EXPECT_THROW(conv.forward(bx, bwo, bws, by.buffer(), 4), clps::Error);
}

// The first 4D convolution's backward (both weight gradients from x and dy) against the
// references by the definitions (spatial backwardData into the photometric weight gradient; the
// spatial weight gradient of z = photometric(x)): the model's shape at an odd map width and at
// w = 48, a non-square tile, odd channel counts (f and cout not multiples of the vector width,
// cout over one vector), a smaller batch than built; cin other than 1 is refused.
TEST(FirstConv4dBackward, MatchesReference) {
  auto& ctx = testContext();
  const std::vector<std::pair<nn::FusedConv4dShape, int>> cases = {
      {{2, 5, 5, 7, 1, 16, 16, true}, 2},  {{1, 5, 6, 9, 1, 16, 16, true}, 1},
      {{1, 4, 5, 13, 1, 5, 17, false}, 1}, {{3, 5, 5, 11, 1, 16, 16, true}, 2},
      {{1, 3, 3, 1, 1, 3, 5, false}, 1},   {{1, 5, 5, modelMapWidth(), 1, 16, 16, true}, 1},
  };
  for (const auto& [s, n] : cases) {
    SCOPED_TRACE("n=" + std::to_string(n) + "/" + std::to_string(s.n) + " b=" + std::to_string(s.bh) + "x" +
                 std::to_string(s.bw) + " w=" + std::to_string(s.w) + " f=" + std::to_string(s.f) +
                 " cout=" + std::to_string(s.cout));
    TestRng rng;
    nn::FirstConv4dBackward op(ctx, s);
    nn::FusedConv4dShape used = s;
    used.n = n;
    const auto x = rng.uniformVector(used.photometric().inputCount());
    const auto dy = rng.uniformVector(used.spatial().outputCount());
    const auto wo = rng.uniformVector(s.photometric().weightCount());
    const auto ws = rng.uniformVector(s.spatial().weightCount());
    CanaryBuffer bx(ctx, x.size()), bdy(ctx, dy.size()), bwo(ctx, wo.size()), bws(ctx, ws.size()),
        bdwo(ctx, s.photometric().weightCount()), bdws(ctx, s.spatial().weightCount());
    bx.write(x);
    bdy.write(dy);
    bwo.write(wo);
    bws.write(ws);
    op.backward(bx, bdy, bwo, bws, bdwo.buffer(), bdws.buffer(), n);
    ctx.finish();
    EXPECT_TRUE(compareNear("first backward dwo", bdwo.read(),
                            nn::ref::firstConv4dPhotometricWeightGradient(used, toDouble(x), toDouble(dy), toDouble(ws)),
                            kBackwardTol));
    EXPECT_TRUE(compareNear("first backward dws", bdws.read(),
                            nn::ref::firstConv4dSpatialWeightGradient(used, toDouble(x), toDouble(dy), toDouble(wo)),
                            kBackwardTol));
    EXPECT_TRUE(bdwo.canaryIntact("first backward dwo"));
    EXPECT_TRUE(bdws.canaryIntact("first backward dws"));
  }
  EXPECT_THROW(nn::FirstConv4dBackward(ctx, nn::FusedConv4dShape{1, 5, 5, 7, 3, 16, 16, true}), clps::Error);
}

// The pair at one output position as one 4D convolution, forward and backward, against the two
// ops' references in sequence: forward = spatial(photometric(x)) [+ ReLU]; with dz the spatial
// backwardData of dy, dx = photometric backwardData of dz, dwo = photometric weight gradient of
// (x, dz), dws = spatial weight gradient of (photometric(x), dy). The model's second pair (at an
// odd map width and at its own), odd channel counts (cin, f, cout unequal, not multiples of a
// vector), w = 1, a smaller batch than built, dx skipped; a tile (bh > 3) is refused.
TEST(CombinedConv4d, MatchesTheTwoOpsReferences) {
  auto& ctx = testContext();
  struct Case {
    nn::FusedConv4dShape shape;
    int n;
    bool wantDx;
  };
  const std::vector<Case> cases = {
      {{2, 3, 3, 7, 16, 16, 16, true}, 2, true},
      {{1, 3, 3, 9, 5, 4, 17, false}, 1, true},
      {{3, 3, 3, 9, 16, 16, 16, true}, 2, true},
      {{2, 3, 3, 1, 3, 3, 5, true}, 2, true},
      {{1, 3, 3, modelMapWidth(), 16, 16, 16, true}, 1, true},
      {{1, 3, 3, 9, 16, 16, 16, true}, 1, false},
  };
  for (const auto& [s, n, wantDx] : cases) {
    SCOPED_TRACE("n=" + std::to_string(n) + "/" + std::to_string(s.n) + " w=" + std::to_string(s.w) +
                 " cin=" + std::to_string(s.cin) + " f=" + std::to_string(s.f) + " cout=" + std::to_string(s.cout));
    TestRng rng;
    nn::CombinedConv4d op(ctx, s);
    nn::FusedConv4dShape used = s;
    used.n = n;
    const auto x = rng.uniformVector(used.photometric().inputCount());
    const auto dy = rng.uniformVector(used.spatial().outputCount());
    // Weights of the scale of trained ones (sums of up to 81 x 9 x 16 products stay within
    // float's reach of the tolerances).
    const auto wo = rng.uniformVector(s.photometric().weightCount(), -0.25f, 0.25f);
    const auto ws = rng.uniformVector(s.spatial().weightCount(), -0.25f, 0.25f);
    CanaryBuffer bx(ctx, x.size()), bdy(ctx, dy.size()), bwo(ctx, wo.size()), bws(ctx, ws.size()), by(ctx, dy.size()),
        bdx(ctx, x.size()), bdwo(ctx, wo.size()), bdws(ctx, ws.size());
    bx.write(x);
    bdy.write(dy);
    bwo.write(wo);
    bws.write(ws);
    op.forward(bx, bwo, bws, by.buffer(), n);
    cl::Buffer& dx = bdx.buffer();
    op.backward(bx, bdy, bwo, bws, wantDx ? &dx : nullptr, bdwo.buffer(), bdws.buffer(), n);
    ctx.finish();
    const auto xd = toDouble(x), dyd = toDouble(dy), wod = toDouble(wo), wsd = toDouble(ws);
    const auto dz = nn::ref::spatialConvBackwardData(used.spatial(), dyd, wsd);
    EXPECT_TRUE(
        compareNear("combined forward", by.read(), nn::ref::fusedConv4dForward(used, xd, wod, wsd), kForwardTol));
    if (wantDx) {
      EXPECT_TRUE(compareNear("combined dx", bdx.read(),
                              nn::ref::photometricConvBackwardData(used.photometric(), dz, wod), kBackwardTol));
    } else {  // not asked for: left as it was
      for (float v : bdx.read()) ASSERT_EQ(v, CanaryBuffer::kSentinel);
    }
    EXPECT_TRUE(compareNear("combined dwo", bdwo.read(),
                            nn::ref::photometricConvBackwardWeights(used.photometric(), xd, dz), kBackwardTol));
    const auto z = nn::ref::photometricConvForward(used.photometric(), xd, wod);
    EXPECT_TRUE(compareNear("combined dws", bdws.read(), nn::ref::spatialConvBackwardWeights(used.spatial(), z, dyd),
                            kBackwardTol));
    EXPECT_TRUE(by.canaryIntact("combined y"));
    EXPECT_TRUE(bdx.canaryIntact("combined dx"));
    EXPECT_TRUE(bdwo.canaryIntact("combined dwo"));
    EXPECT_TRUE(bdws.canaryIntact("combined dws"));
  }
  EXPECT_THROW(nn::CombinedConv4d(ctx, nn::FusedConv4dShape{1, 5, 5, 7, 16, 16, 16, true}), clps::Error);
  EXPECT_THROW(nn::CombinedConv4d(ctx, nn::FusedConv4dShape{1, 3, 4, 7, 16, 16, 16, true}), clps::Error);
}
