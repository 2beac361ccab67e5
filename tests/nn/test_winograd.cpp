// Winograd F(m x m, 3 x 3) convolutions (kernels/winograd.cl via Conv2d and PhotometricConv with
// the winograd.* entries forced): forward, two-input forward, stacked planes and backwardData on
// the device against the double references, on sizes that are not multiples of any tile, with
// canaries after every output.
//
// Tolerance: detail::winogradTolerance, the direct kernels' scaled by the transforms' error
// growth (9 for m = 2, 190 for m = 4; clps/nn/winograd.hpp); the weight gradient's
// detail::winogradWeightTolerance, the direct backward tolerance times ||B^T|| ||A|| ||G^T|| (8 for
// m = 2, 250 for m = 4). The references are the direct ops' double references, whose backward
// passes tests/nn/test_conv2d.cpp and test_photometric_conv.cpp check against central finite
// differences. The test prints the measured errors.
// CLPS_TEST_LABEL_DEVICE
#include <cmath>
#include <vector>

#include "clps/nn/conv2d.hpp"
#include "clps/nn/photometric_conv.hpp"
#include "support/ops.hpp"
#include "support/harness.hpp"

using namespace clps;
using namespace clps::nn;
using clps::testing::CanaryBuffer;
using clps::testing::compareNear;
using clps::testing::onSimulator;
using clps::testing::testContext;
using clps::testing::toDouble;
using clps::testing::upload;
using clps::testing::TestRng;

namespace {

Tolerance scaled(Tolerance t, int tile) { return detail::winogradTolerance(t, tile); }

std::string forcing(int tile) {
  return "winograd.forward_tile=" + std::to_string(tile) + " winograd.backward_data_tile=" + std::to_string(tile) +
         " winograd.backward_weights_tile=" + std::to_string(tile) +
         " winograd.min_channels=1 winograd.min_side=1 winograd.weights_min_side=1 winograd.f4_min_side=1";
}

double maxAbsError(const std::vector<float>& got, const std::vector<double>& ref) {
  double e = 0;
  for (size_t i = 0; i < got.size(); ++i) e = std::max(e, std::abs(got[i] - ref[i]));
  return e;
}

void checkShape(cl::Context& ctx, const Conv2dShape& s, int tile, TestRng& rng) {
  SCOPED_TRACE(s.describe() + " F(" + std::to_string(tile) + "x" + std::to_string(tile) + ",3x3)");
  Conv2d op(ctx, s);
  ASSERT_EQ(op.winogradTile(ConvPass::Forward), tile);
  ASSERT_EQ(op.winogradTile(ConvPass::BackwardData), tile);
  ASSERT_EQ(op.winogradTile(ConvPass::BackwardWeights), tile);
  const float scale = 1.f / std::sqrt(float(9 * s.cin));
  const auto x = rng.uniformVector(s.inputCount());
  const auto w = rng.uniformVector(s.weightCount(), -scale, scale);
  const auto dy = rng.uniformVector(s.outputCount());
  CanaryBuffer bx(ctx, s.inputCount()), bw(ctx, s.weightCount()), bdy(ctx, s.outputCount());
  bx.write(x);
  bw.write(w);
  bdy.write(dy);
  CanaryBuffer by(ctx, s.outputCount()), bdx(ctx, s.inputCount()), bdw(ctx, s.weightCount());
  bdw.write(std::vector<float>(s.weightCount(), 1e30f));  // a pass that accumulates instead of overwriting fails
  op.forward(bx, bw, by.buffer());
  op.backwardData(bdy, bw, bdx.buffer());
  op.backwardWeights(bx, bdy, bdw.buffer());
  ctx.finish();
  const auto yRef = ref::conv2dForward(s, toDouble(x), toDouble(w));
  const auto dxRef = ref::conv2dBackwardData(s, toDouble(dy), toDouble(w));
  const auto dwRef = ref::conv2dBackwardWeights(s, toDouble(x), toDouble(dy));
  const auto y = by.read(), dx = bdx.read(), dw = bdw.read();
  std::cout << s.describe() << " m=" << tile << ": max |error| forward " << maxAbsError(y, yRef) << ", backwardData "
            << maxAbsError(dx, dxRef) << ", backwardWeights " << maxAbsError(dw, dwRef) << "\n";
  EXPECT_TRUE(compareNear("forward", y, yRef, scaled(kForwardTol, tile)));
  EXPECT_TRUE(compareNear("backwardData", dx, dxRef, scaled(kBackwardTol, tile)));
  EXPECT_TRUE(compareNear("backwardWeights", dw, dwRef, detail::winogradWeightTolerance(kBackwardTol, tile)));
  EXPECT_TRUE(by.canaryIntact("forward y"));
  EXPECT_TRUE(bdx.canaryIntact("backwardData dx"));
  EXPECT_TRUE(bdw.canaryIntact("backwardWeights dw"));
  EXPECT_TRUE(bx.canaryIntact("x"));
  EXPECT_TRUE(bdy.canaryIntact("dy"));
}

}  // namespace

TEST(WinogradDevice, OddSizesAndChannelCounts) {
  TestRng rng;
  const std::vector<Conv2dShape> shapes =
      onSimulator() ? std::vector<Conv2dShape>{{1, 7, 5, 3, 17, 3, true}, {2, 5, 6, 16, 9, 3, false}}
                    : std::vector<Conv2dShape>{{1, 7, 5, 3, 17, 3, true},    {2, 13, 11, 17, 33, 3, false},
                                               {1, 5, 7, 33, 1, 3, false},   {1, 3, 2, 5, 9, 3, true},
                                               {1, 1, 1, 2, 3, 3, false},    {3, 9, 10, 16, 16, 3, true},
                                               {2, 6, 6, 128, 64, 3, true},  {4, 16, 16, 32, 32, 3, false}};
  for (int tile : {2, 4}) {
    cl::Context ctx(testContext().device(), forcing(tile));
    for (const auto& s : shapes) checkShape(ctx, s, tile, rng);
  }
}

TEST(WinogradDevice, TwoInputsGiveTheConvolutionOfTheirConcatenation) {
  TestRng rng;
  struct Case {
    Conv2dShape joined;
    int first;
  };
  const std::vector<Case> cases = {{{2, 6, 6, 32, 16, 3, true}, 16}, {{1, 7, 5, 17, 9, 3, false}, 5}};
  for (int tile : {2, 4}) {
    cl::Context ctx(testContext().device(), forcing(tile));
    for (const auto& [joined, first] : cases) {
      Conv2dShape split = joined;
      split.firstInputChannels = first;
      SCOPED_TRACE(split.describe() + " m=" + std::to_string(tile));
      const size_t pixels = size_t(joined.n) * joined.h * joined.w;
      const int second = joined.cin - first;
      const auto x1 = rng.uniformVector(pixels * first), x2 = rng.uniformVector(pixels * second);
      const float scale = 1.f / std::sqrt(float(9 * joined.cin));
      const auto w = rng.uniformVector(joined.weightCount(), -scale, scale);
      std::vector<float> x(pixels * joined.cin);
      for (size_t p = 0; p < pixels; ++p) {
        std::copy_n(x1.begin() + p * first, first, x.begin() + p * joined.cin);
        std::copy_n(x2.begin() + p * second, second, x.begin() + p * joined.cin + first);
      }
      Conv2d op(ctx, split);
      ASSERT_EQ(op.winogradTile(ConvPass::Forward), tile);
      CanaryBuffer y(ctx, joined.outputCount());
      op.forward(upload(ctx, x1), upload(ctx, x2), upload(ctx, w), y.buffer());
      EXPECT_TRUE(y.canaryIntact("y"));
      EXPECT_TRUE(compareNear("two-input forward", y.read(), ref::conv2dForward(joined, toDouble(x), toDouble(w)),
                              scaled(kForwardTol, tile)));
    }
  }
}

TEST(WinogradDevice, TheDeviceTableChoosesByChannelsAndMapSize) {
  // min_channels and min_side send thin convolutions and small maps to the direct kernel,
  // f4_min_side the narrower maps to F(2x2); tile 0 sends every one to the direct kernel.
  cl::Context ctx(testContext().device(),
                  forcing(4) + " winograd.min_channels=16 winograd.min_side=6 winograd.f4_min_side=12");
  EXPECT_EQ(Conv2d(ctx, Conv2dShape{1, 12, 16, 16, 32, 3, true}).winogradTile(ConvPass::Forward), 4);
  EXPECT_EQ(Conv2d(ctx, Conv2dShape{1, 8, 16, 16, 32, 3, true}).winogradTile(ConvPass::BackwardData), 2);
  EXPECT_EQ(Conv2d(ctx, Conv2dShape{1, 5, 16, 16, 32, 3, true}).winogradTile(ConvPass::Forward), 0);
  EXPECT_EQ(Conv2d(ctx, Conv2dShape{1, 12, 12, 8, 32, 3, true}).winogradTile(ConvPass::Forward), 0);
  EXPECT_EQ(Conv2d(ctx, Conv2dShape{1, 12, 12, 16, 32, 1, true}).winogradTile(ConvPass::Forward), 0);
  cl::Context direct(testContext().device(), "winograd.forward_tile=0 winograd.backward_data_tile=0");
  EXPECT_EQ(Conv2d(direct, Conv2dShape{1, 8, 8, 16, 32, 3, true}).winogradTile(ConvPass::BackwardData), 0);
}

TEST(WinogradDevice, PhotometricConvolutionWithStackedPlanes) {
  // The combined second pair's form (9 planes) and a single plane, forward (ReLU) and
  // backwardData (dx written as planes).
  TestRng rng;
  const std::vector<PhotometricConvShape> shapes =
      onSimulator() ? std::vector<PhotometricConvShape>{{1, 1, 1, 6, 4, 8, 3, true}}
                    : std::vector<PhotometricConvShape>{{2, 1, 1, 13, 16, 16, 9, false}, {1, 2, 1, 10, 5, 12, 3, true},
                                                        {3, 1, 1, 9, 16, 16, 1, true}};
  for (int tile : {2, 4}) {
    cl::Context ctx(testContext().device(), forcing(tile));
    for (const auto& s : shapes) {
      SCOPED_TRACE("maps " + std::to_string(s.maps()) + " w " + std::to_string(s.w) + " " + std::to_string(s.planes) +
                   "x" + std::to_string(s.cin) + "->" + std::to_string(s.cout) + " m=" + std::to_string(tile));
      PhotometricConv op(ctx, s);
      ASSERT_EQ(op.winogradTile(ConvPass::Forward), tile);
      ASSERT_EQ(op.winogradTile(ConvPass::BackwardData), tile);
      ASSERT_EQ(op.winogradTile(ConvPass::BackwardWeights), tile);
      const float scale = 1.f / std::sqrt(float(9 * s.stackedCin()));
      const auto x = rng.uniformVector(s.inputCount()), dy = rng.uniformVector(s.outputCount());
      const auto w = rng.uniformVector(s.weightCount(), -scale, scale);
      CanaryBuffer by(ctx, s.outputCount()), bdx(ctx, s.inputCount());
      op.forward(upload(ctx, x), upload(ctx, w), by.buffer());
      op.backwardData(upload(ctx, dy), upload(ctx, w), bdx.buffer());
      EXPECT_TRUE(compareNear("forward", by.read(), ref::photometricConvForward(s, toDouble(x), toDouble(w)),
                              scaled(kForwardTol, tile)));
      EXPECT_TRUE(compareNear("backwardData", bdx.read(),
                              ref::photometricConvBackwardData(s, toDouble(dy), toDouble(w)),
                              scaled(kBackwardTol, tile)));
      EXPECT_TRUE(by.canaryIntact("forward y"));
      EXPECT_TRUE(bdx.canaryIntact("backwardData dx"));
      CanaryBuffer bdw(ctx, s.weightCount());
      bdw.write(std::vector<float>(s.weightCount(), 1e30f));
      op.backwardWeights(upload(ctx, x), upload(ctx, dy), bdw.buffer());
      const auto dw = bdw.read();
      const auto dwRef = ref::photometricConvBackwardWeights(s, toDouble(x), toDouble(dy));
      std::cout << "photometric m=" << tile << ": max |error| backwardWeights " << maxAbsError(dw, dwRef) << "\n";
      EXPECT_TRUE(compareNear("backwardWeights", dw, dwRef, detail::winogradWeightTolerance(kBackwardTol, tile)));
      EXPECT_TRUE(bdw.canaryIntact("backwardWeights dw"));
    }
  }
}

TEST(WinogradDevice, TheOpCaseChecksEveryPassWithCanaries) {
  // winogradConv2dCase through the op checker (sentinel outputs, canaries, inputs unchanged),
  // as clps-bench winograd checks before timing; the call batch below the built one too.
  TestRng rng;
  const Conv2dShape s = onSimulator() ? Conv2dShape{2, 5, 6, 16, 9, 3, true} : Conv2dShape{3, 13, 11, 17, 33, 3, true};
  for (int tile : {2, 4}) {
    cl::Context ctx(testContext().device(), forcing(tile));
    const OpCase c = winogradConv2dCase(s, tile);
    for (int n : {s.n, 1}) {
      const OpCheck check = checkOpCase(ctx, c, n, rng.engine()());
      EXPECT_TRUE(check.passed()) << "m=" << tile << " n=" << n << ": " << check.failures();
    }
  }
}
