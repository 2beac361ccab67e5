// The weight average (kernels/weight_average.cl) against its reference over several updates with
// the warm-up rate, its start and restore, and the guard of its decay.
// CLPS_TEST_LABEL_DEVICE
#include "clps/nn/weight_average.hpp"
#include "clps/runtime/error.hpp"
#include "support/ops.hpp"
#include "support/harness.hpp"

using namespace clps;
using namespace clps::nn;
using namespace clps::testing;

TEST(WeightAverage, MatchesReferenceOverSeveralUpdatesWithTheWarmUpRate) {
  auto& ctx = testContext();
  TestRng rng;
  for (size_t count : {1u, 17u, 1037u}) {
    SCOPED_TRACE("count " + std::to_string(count));
    auto p = rng.uniformVector(count);
    cl::Buffer params = upload(ctx, p);
    WeightAverage average(ctx, count, 0.75, true);
    average.startFrom(params);
    std::vector<double> expected = toDouble(p);
    CanaryBuffer moved(ctx, count);
    for (int n = 0; n < 6; ++n) {
      p = rng.uniformVector(count);
      moved.write(p);
      average.update(moved.buffer());
      ref::weightAverageStep(expected, toDouble(p), WeightAverage::decayAt(0.75, n, true));
    }
    EXPECT_EQ(average.updates(), 6);
    EXPECT_TRUE(compareNear("weight average", average.average().read<float>(count), expected, {1e-7, 1e-5}));
    EXPECT_TRUE(moved.canaryIntact("weight average params"));
  }
}

TEST(WeightAverage, TheRateWarmsUpToTheDecayOnlyWhenAsked) {
  EXPECT_DOUBLE_EQ(WeightAverage::decayAt(0.999, 0, true), 0.1);  // the first update keeps 90% of the new weights
  EXPECT_DOUBLE_EQ(WeightAverage::decayAt(0.999, 10, true), 11.0 / 20.0);
  EXPECT_DOUBLE_EQ(WeightAverage::decayAt(0.999, 100000, true), 0.999);
  EXPECT_DOUBLE_EQ(WeightAverage::decayAt(0.5, 3, true), 4.0 / 13.0);  // the warm-up rate until it passes the decay
  EXPECT_DOUBLE_EQ(WeightAverage::decayAt(0.5, 10, true), 0.5);
  EXPECT_DOUBLE_EQ(WeightAverage::decayAt(0.999, 0, false), 0.999);
  EXPECT_DOUBLE_EQ(WeightAverage::decayAt(0.999, 10, false), 0.999);
}

TEST(WeightAverage, WeightsThatStayPutLeaveTheAverageExactly) {
  auto& ctx = testContext();
  const std::vector<float> w = {0.1f, -3.7e-5f, 12345.678f, 1e-30f, 0.0f};
  cl::Buffer params = upload(ctx, w);
  WeightAverage average(ctx, w.size(), 0.999, true);
  average.startFrom(params);
  for (int n = 0; n < 5; ++n) average.update(params);
  EXPECT_EQ(average.average().read<float>(w.size()), w);
}

TEST(WeightAverage, RestoreSetsTheAverageAndItsUpdates) {
  auto& ctx = testContext();
  WeightAverage average(ctx, 3, 0.9, false);
  average.restore({1.0f, 2.0f, 3.0f}, 5);
  EXPECT_EQ(average.updates(), 5);
  cl::Buffer params = upload(ctx, std::vector<float>{2.0f, 2.0f, 2.0f});
  average.update(params);  // no warm-up: rate 0.9 at once, 0.9 * a + 0.1 * 2
  const auto a = average.average().read<float>(3);
  EXPECT_NEAR(a[0], 1.1f, 1e-6);
  EXPECT_EQ(a[1], 2.0f);
  EXPECT_NEAR(a[2], 2.9f, 1e-6);
  EXPECT_THROW(average.restore({1.0f}, 0), clps::Error);
  EXPECT_THROW(WeightAverage(ctx, 3, 1.0, true), clps::Error);
  EXPECT_THROW(WeightAverage(ctx, 3, 0.0, true), clps::Error);
}
