// The spatial convolution (3x3 'valid' over the spatial axes, fused ReLU) on the device against
// its scalar reference, and the reference's backward against central finite differences.
// CLPS_TEST_LABEL_DEVICE
#include <gtest/gtest.h>

#include <vector>

#include "clps/nn/spatial_conv.hpp"
#include "support/harness.hpp"

using namespace clps;
using clps::nn::SpatialConv;
using clps::nn::SpatialConvShape;
using clps::testing::CanaryBuffer;
using clps::testing::compareNear;
using clps::testing::kBackwardTol;
using clps::testing::kForwardTol;
using clps::testing::testContext;
using clps::testing::TestRng;

namespace {

std::vector<double> toDouble(const std::vector<float>& v) { return {v.begin(), v.end()}; }

// The model's observation-map width, 48; 24 on the simulator (Oclgrind), a quarter of the cells.
int modelMapWidth() { return clps::testing::onSimulator() ? 24 : 48; }

std::string describe(const SpatialConvShape& s) {
  return "n=" + std::to_string(s.n) + " b=" + std::to_string(s.bh) + "x" + std::to_string(s.bw) +
         " w=" + std::to_string(s.w) + " cin=" + std::to_string(s.cin) + " cout=" + std::to_string(s.cout) +
         (s.relu ? " relu" : "");
}

void checkAgainstReference(const SpatialConvShape& built, int n) {
  SCOPED_TRACE(describe(built) + " called with n=" + std::to_string(n));
  auto& ctx = testContext();
  TestRng rng;
  SpatialConv conv(ctx, built);
  SpatialConvShape s = built;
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

  const auto yRef = nn::ref::spatialConvForward(s, toDouble(x), toDouble(w));
  EXPECT_TRUE(compareNear("forward", by.read(), yRef, kForwardTol));
  if (s.relu) {  // the reference really clamps (else the check above proves nothing about ReLU)
    size_t zeros = 0;
    for (double v : yRef) zeros += v == 0.0;
    EXPECT_GT(zeros, yRef.size() / 4);
  }
  EXPECT_TRUE(compareNear("backwardData", bdx.read(), nn::ref::spatialConvBackwardData(s, toDouble(dy), toDouble(w)),
                          kBackwardTol));
  EXPECT_TRUE(compareNear("backwardWeights", bdw.read(),
                          nn::ref::spatialConvBackwardWeights(s, toDouble(x), toDouble(dy)), kBackwardTol));
  EXPECT_TRUE(by.canaryIntact("forward y"));
  EXPECT_TRUE(bdx.canaryIntact("backwardData dx"));
  EXPECT_TRUE(bdw.canaryIntact("backwardWeights dw"));
  EXPECT_TRUE(bx.canaryIntact("x"));
  EXPECT_TRUE(bdy.canaryIntact("dy"));
  EXPECT_EQ(bx.read(), x);
}

}  // namespace

// The model's two spatial convolutions (5x5 -> 3x3 and 3x3 -> 1x1) at odd map widths, batch 1.
TEST(SpatialConv, ModelShapesMatchReference) {
  checkAgainstReference({1, 5, 5, 7, 16, 16, true}, 1);
  checkAgainstReference({1, 3, 3, 9, 16, 16, true}, 1);
  checkAgainstReference({2, 5, 5, 13, 16, 16, false}, 2);
  checkAgainstReference({1, 3, 3, modelMapWidth(), 16, 16, true}, 1);
}

// Non-square spatial extents (the fully-convolutional tiles of issue 6) and odd channel counts.
TEST(SpatialConv, NonSquareAndOddChannelsMatchReference) {
  checkAgainstReference({1, 4, 6, 7, 3, 5, false}, 1);
  checkAgainstReference({2, 6, 4, 9, 5, 3, true}, 2);
  checkAgainstReference({1, 3, 5, 13, 17, 17, false}, 1);
  checkAgainstReference({1, 3, 3, 7, 1, 16, true}, 1);
  checkAgainstReference({1, 3, 3, 9, 16, 1, false}, 1);
}

// Rows wider than a work-item's column block (forward 9 columns, backwardData 11: blocks of 4,
// the last shifted back) and maps with fewer cells than a work-item's cell block.
TEST(SpatialConv, ColumnBlocksAndTinyMapsMatchReference) {
  checkAgainstReference({1, 12, 11, 5, 16, 16, true}, 1);
  checkAgainstReference({2, 4, 9, 3, 7, 20, false}, 2);
  checkAgainstReference({1, 5, 5, 1, 16, 16, false}, 1);
  checkAgainstReference({2, 3, 3, 2, 16, 16, true}, 2);
}

TEST(SpatialConv, SmallerBatchThanBuilt) {
  checkAgainstReference({3, 5, 5, 7, 16, 16, true}, 1);
  checkAgainstReference({3, 5, 5, 7, 16, 16, true}, 2);
}

// The reference backward (w.r.t. the pre-ReLU output, so without ReLU) against central finite
// differences of L = <conv(x, w), g> in double.
TEST(SpatialConvReference, BackwardMatchesFiniteDifferences) {
  TestRng rng;
  const SpatialConvShape s{2, 4, 5, 2, 2, 3, false};
  std::vector<double> x = toDouble(rng.uniformVector(s.inputCount()));
  std::vector<double> w = toDouble(rng.uniformVector(s.weightCount()));
  const std::vector<double> g = toDouble(rng.uniformVector(s.outputCount()));
  auto loss = [&] {
    const auto y = nn::ref::spatialConvForward(s, x, w);
    double l = 0;
    for (size_t i = 0; i < y.size(); ++i) l += y[i] * g[i];
    return l;
  };
  const auto dx = nn::ref::spatialConvBackwardData(s, g, w);
  const auto dw = nn::ref::spatialConvBackwardWeights(s, x, g);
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

TEST(SpatialConv, BadShapesAndBuffersAreClearErrors) {
  auto& ctx = testContext();
  EXPECT_THROW(SpatialConv(ctx, {1, 2, 5, 8, 16, 16, false}), clps::Error);  // 'valid' 3x3 needs >= 3
  EXPECT_THROW(SpatialConv(ctx, {1, 5, 5, 8, 16, 0, false}), clps::Error);
  const SpatialConvShape s{2, 3, 3, 8, 16, 16, true};
  SpatialConv conv(ctx, s);
  cl::Buffer x(ctx, s.inputCount() * 4), w(ctx, s.weightCount() * 4), y(ctx, s.outputCount() * 4);
  cl::Buffer small(ctx, 16);
  EXPECT_THROW(conv.forward(x, w, y, 3), clps::Error);
  EXPECT_THROW(conv.forward(x, w, small), clps::Error);
  EXPECT_THROW(conv.backwardData(y, w, small), clps::Error);
  try {
    conv.backwardWeights(x, y, small);
    FAIL() << "a too small weight gradient was accepted";
  } catch (const clps::Error& e) {
    EXPECT_NE(std::string(e.what()).find("dweights"), std::string::npos) << e.what();
  }
}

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
