// Channel concatenation (kernels/concat.cl) against its reference, the reference backward against
// finite differences, the skip-accumulation flag, canaries.
// CLPS_TEST_LABEL_DEVICE
#include "clps/nn/concat.hpp"
#include "support/ops.hpp"
#include "support/harness.hpp"

using namespace clps;
using namespace clps::nn;
using namespace clps::testing;

namespace {

void check(ImageShape a, int cb, bool accumulateSkip) {
  SCOPED_TRACE(a.str() + " + " + std::to_string(cb) + (accumulateSkip ? " accumulate" : " overwrite"));
  auto& ctx = testContext();
  TestRng rng;
  const ImageShape b{a.n, a.h, a.w, cb};
  ChannelConcat cat(ctx, a, b);
  ASSERT_EQ(cat.outShape().c, a.c + cb);
  const auto av = rng.uniformVector(a.count()), bv = rng.uniformVector(b.count());
  const auto dy = rng.uniformVector(cat.outShape().count());
  const auto daInit = rng.uniformVector(a.count()), dbInit = rng.uniformVector(b.count());
  cl::Buffer da_ = upload(ctx, av), db_ = upload(ctx, bv), ddy = upload(ctx, dy);
  CanaryBuffer y(ctx, cat.outShape().count()), da(ctx, a.count()), db(ctx, b.count());
  da.write(daInit);
  db.write(dbInit);
  cat.forward(da_, db_, y.buffer());
  cat.backward(ddy, da.buffer(), db.buffer(), accumulateSkip);
  ctx.finish();
  EXPECT_TRUE(compareNear("concat forward", y.read(), ref::concatChannels(toDouble(av), toDouble(bv), a, cb), kForwardTol));
  std::vector<double> daRef, dbRef = toDouble(dbInit);
  ref::concatChannelsBackward(toDouble(dy), a, cb, daRef, dbRef, accumulateSkip);
  EXPECT_TRUE(compareNear("concat backward (upsampled part)", da.read(), daRef, kBackwardTol));
  EXPECT_TRUE(compareNear("concat backward (skip part)", db.read(), dbRef, kBackwardTol));
  EXPECT_TRUE(y.canaryIntact("concat y"));
  EXPECT_TRUE(da.canaryIntact("concat da"));
  EXPECT_TRUE(db.canaryIntact("concat db"));
}

}  // namespace

TEST(ChannelConcat, MatchesReferenceAcrossShapesAndVectorWidths) {
  for (bool acc : {false, true}) {
    check({1, 1, 1, 1}, 1, acc);     // batch 1, one pixel, scalar path
    check({2, 6, 6, 16}, 16, acc);   // the decoder's first level at f = 16
    check({3, 3, 5, 64}, 64, acc);   // four float16 each
    check({2, 5, 7, 3}, 5, acc);     // odd everything
    check({1, 4, 4, 8}, 12, acc);    // float4 (gcd of 8 and 12)
    check({1, 7, 3, 2}, 6, acc);     // float2
  }
}

TEST(ChannelConcat, UpsampledChannelsComeFirstThenTheSkip) {
  auto& ctx = testContext();
  const ImageShape a{1, 1, 2, 2}, b{1, 1, 2, 1};
  ChannelConcat cat(ctx, a, b);
  cl::Buffer da = upload(ctx, {1, 2, 3, 4}), db = upload(ctx, {10, 20}), y(ctx, 6 * 4);
  cat.forward(da, db, y);
  EXPECT_EQ(y.readAll<float>(), (std::vector<float>{1, 2, 10, 3, 4, 20}));
}

TEST(ChannelConcat, ReferenceBackwardMatchesFiniteDifferences) {
  TestRng rng;
  const ImageShape a{2, 3, 2, 3};
  const int cb = 2;
  const auto av = toDouble(rng.uniformVector(a.count())), bv = toDouble(rng.uniformVector(a.pixels() * cb));
  const auto dy = toDouble(rng.uniformVector(a.pixels() * (a.c + cb)));
  auto dot = [&](const std::vector<double>& y) {
    double l = 0;
    for (size_t i = 0; i < y.size(); ++i) l += dy[i] * y[i];
    return l;
  };
  std::vector<double> da, db;
  ref::concatChannelsBackward(dy, a, cb, da, db, false);
  const auto fdA = finiteDifferenceGradient([&](const std::vector<double>& x) { return dot(ref::concatChannels(x, bv, a, cb)); }, av, 1e-3);
  const auto fdB = finiteDifferenceGradient([&](const std::vector<double>& x) { return dot(ref::concatChannels(av, x, a, cb)); }, bv, 1e-3);
  EXPECT_TRUE(compareNear("concat d/da vs finite differences", toFloat(da), fdA, {1e-7, 1e-6}));
  EXPECT_TRUE(compareNear("concat d/db vs finite differences", toFloat(db), fdB, {1e-7, 1e-6}));
}

TEST(ChannelConcat, RejectsMismatchedShapes) {
  EXPECT_THROW(ChannelConcat(testContext(), {1, 4, 4, 2}, {1, 4, 5, 2}), clps::Error);
  EXPECT_THROW(ChannelConcat(testContext(), {2, 4, 4, 2}, {1, 4, 4, 2}), clps::Error);
}
