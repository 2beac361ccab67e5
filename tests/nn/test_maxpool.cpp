// Max-pool 2x2 (kernels/pool.cl) against its reference; the reference backward against finite
// differences; ties, odd sizes, accumulation, canaries.
// CLPS_TEST_LABEL_DEVICE
#include <array>

#include "clps/nn/maxpool.hpp"
#include "support/ops.hpp"
#include "support/harness.hpp"

using namespace clps;
using namespace clps::nn;
using namespace clps::testing;

namespace {

struct Result {
  std::vector<float> y, dx;
};

// Runs forward and backward (dx prefilled with dxInit) on the device, checking canaries.
Result runDevice(const ImageShape& s, const std::vector<float>& x, const std::vector<float>& dy,
                 const std::vector<float>& dxInit, bool accumulate) {
  auto& ctx = testContext();
  MaxPool2x2 pool(ctx, s);
  cl::Buffer dx_in = upload(ctx, x), ddy = upload(ctx, dy);
  CanaryBuffer y(ctx, pool.outShape().count()), dx(ctx, s.count());
  dx.write(dxInit);
  pool.forward(dx_in, y.buffer());
  pool.backward(dx_in, ddy, dx.buffer(), accumulate);
  ctx.finish();
  EXPECT_TRUE(y.canaryIntact("maxpool y"));
  EXPECT_TRUE(dx.canaryIntact("maxpool dx"));
  return {y.read(), dx.read()};
}

void checkShape(const ImageShape& s, bool accumulate) {
  SCOPED_TRACE(s.str() + (accumulate ? " accumulate" : " overwrite"));
  TestRng rng;
  const ImageShape o{s.n, s.h / 2, s.w / 2, s.c};
  auto x = rng.uniformVector(s.count()), dy = rng.uniformVector(o.count()), dxInit = rng.uniformVector(s.count());
  const Result r = runDevice(s, x, dy, dxInit, accumulate);
  EXPECT_TRUE(compareNear("maxpool forward", r.y, ref::maxPool2x2Forward(toDouble(x), s), kForwardTol));
  std::vector<double> dxRef = toDouble(dxInit);
  ref::maxPool2x2Backward(toDouble(x), toDouble(dy), s, dxRef, accumulate);
  EXPECT_TRUE(compareNear("maxpool backward", r.dx, dxRef, kBackwardTol));
}

}  // namespace

TEST(MaxPool, MatchesReferenceAcrossShapesAndVectorWidths) {
  for (bool acc : {false, true}) {
    checkShape({1, 2, 2, 1}, acc);     // one window, batch 1
    checkShape({2, 8, 10, 16}, acc);   // float16 path
    checkShape({3, 6, 4, 8}, acc);     // float8
    checkShape({1, 12, 12, 32}, acc);  // two float16 per pixel
    checkShape({2, 4, 6, 6}, acc);     // float2
    checkShape({2, 10, 14, 5}, acc);   // scalar path, odd channel count
  }
}

TEST(MaxPool, OddSizesDropTheLastRowAndColumnAndGiveThemZeroGradient) {
  const ImageShape s{2, 7, 9, 3};
  for (bool acc : {false, true}) checkShape(s, acc);
  TestRng rng;
  auto x = rng.uniformVector(s.count());
  for (size_t i = 0; i < x.size(); ++i) x[i] += 10;  // the tail would win every window it were in
  const ImageShape o{2, 3, 4, 3};
  const auto dy = std::vector<float>(o.count(), 1.0f);
  const std::vector<float> init(s.count(), 5.0f);
  const Result over = runDevice(s, x, dy, init, false), acc = runDevice(s, x, dy, init, true);
  for (int n = 0; n < s.n; ++n)
    for (int y = 0; y < s.h; ++y)
      for (int xx = 0; xx < s.w; ++xx)
        for (int c = 0; c < s.c; ++c) {
          if (y < 6 && xx < 8) continue;
          EXPECT_EQ(over.dx[s.at(n, y, xx, c)], 0.0f) << "tail cell " << y << "," << xx;
          EXPECT_EQ(acc.dx[s.at(n, y, xx, c)], 5.0f) << "tail cell " << y << "," << xx;
        }
  EXPECT_EQ(over.y.size(), o.count());
}

TEST(MaxPool, TiesSendTheGradientToTheFirstElementInRowMajorOrder) {
  // Channel k of the single window holds a tie pattern; the expected winner is listed.
  //   (0,0) (0,1) (1,0) (1,1)      winner
  const std::vector<std::array<float, 4>> windows = {
      {1, 1, 1, 1},  // 0
      {0, 2, 2, 2},  // 1
      {0, 1, 2, 2},  // 2
      {3, 0, 0, 3},  // 0
      {0, 0, 0, 0},  // 0
      {-1, -1, -2, -1},  // 0
      {0, 2, 1, 2},  // 1
      {1, 1, 2, 1},  // 2
  };
  const int expected[] = {0, 1, 2, 0, 0, 0, 1, 2};
  for (int width : {1, 8}) {  // scalar path (8 windows x 1 channel... ) and vector path (1 window x 8 channels)
    SCOPED_TRACE(width == 1 ? "channels = 1" : "channels = 8");
    const int c = width == 1 ? 1 : 8, nWindows = width == 1 ? 8 : 1;
    const ImageShape s{nWindows, 2, 2, c};
    std::vector<float> x(s.count());
    for (int k = 0; k < 8; ++k)
      for (int e = 0; e < 4; ++e) {
        const int n = width == 1 ? k : 0, ch = width == 1 ? 0 : k;
        x[s.at(n, e / 2, e % 2, ch)] = windows[k][e];
      }
    const std::vector<float> dy(8, 1.0f);
    const Result r = runDevice(s, x, dy, std::vector<float>(s.count(), 0.0f), false);
    std::vector<double> dxRef;
    ref::maxPool2x2Backward(toDouble(x), toDouble(dy), s, dxRef, false);
    for (int k = 0; k < 8; ++k)
      for (int e = 0; e < 4; ++e) {
        const int n = width == 1 ? k : 0, ch = width == 1 ? 0 : k;
        const float want = e == expected[k] ? 1.0f : 0.0f;
        EXPECT_EQ(r.dx[s.at(n, e / 2, e % 2, ch)], want) << "window " << k << " element " << e;
        EXPECT_EQ(dxRef[s.at(n, e / 2, e % 2, ch)], want) << "reference, window " << k << " element " << e;
      }
  }
}

TEST(MaxPool, ReferenceBackwardMatchesFiniteDifferences) {
  TestRng rng;
  const ImageShape s{2, 5, 6, 3};  // odd height: the dropped row must get zero
  // Distinct values 0.01 apart and a step of 1e-4: no perturbation changes an argmax.
  const auto x = distinctValues(s.count(), 0.01, rng.engine());
  const auto dy = toDouble(rng.uniformVector(s.count() / 4));
  auto loss = [&](const std::vector<double>& xx) {
    const auto y = ref::maxPool2x2Forward(xx, s);
    double l = 0;
    for (size_t i = 0; i < y.size(); ++i) l += dy[i] * y[i];
    return l;
  };
  std::vector<double> dx;
  ref::maxPool2x2Backward(x, dy, s, dx, false);
  const auto fd = finiteDifferenceGradient(loss, x, 1e-4);
  EXPECT_TRUE(compareNear("maxpool reference backward vs finite differences", toFloat(dx), fd, {1e-7, 1e-6}));
}

TEST(MaxPool, RejectsTooSmallInputsAndShortBuffers) {
  auto& ctx = testContext();
  EXPECT_THROW(MaxPool2x2(ctx, {1, 1, 4, 1}), clps::Error);
  MaxPool2x2 pool(ctx, {1, 4, 4, 2});
  cl::Buffer small(ctx, 4), x(ctx, 32 * 4);
  EXPECT_THROW(pool.forward(x, small), clps::Error);
}
