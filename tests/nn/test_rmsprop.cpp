// RMSprop (kernels/rmsprop.cl) against its reference over several steps, and the tf.keras 2.x
// formula pinned by values that tell it apart from the epsilon-inside-the-root variants.
// CLPS_TEST_LABEL_DEVICE
#include <cmath>

#include "clps/nn/rmsprop.hpp"
#include "support/ops.hpp"
#include "support/harness.hpp"

using namespace clps;
using namespace clps::nn;
using namespace clps::testing;

TEST(RmsProp, MatchesReferenceOverSeveralStepsWithAChangingLearningRate) {
  auto& ctx = testContext();
  TestRng rng;
  for (size_t count : {1u, 17u, 1037u}) {
    SCOPED_TRACE("count " + std::to_string(count));
    auto p = rng.uniformVector(count);
    CanaryBuffer params(ctx, count);
    params.write(p);
    RmsProp opt(ctx, count);
    std::vector<double> pRef = toDouble(p), ms(count, 0.0);
    for (int step = 0; step < 4; ++step) {
      const auto g = rng.uniformVector(count, -1e-2f, 1e-2f);
      const float lr = 1e-3f * std::pow(0.985f, static_cast<float>(step));
      cl::Buffer grads = upload(ctx, g);
      opt.step(params.buffer(), grads, lr);
      ref::rmsPropStep(pRef, toDouble(g), ms, lr);
    }
    ctx.finish();
    EXPECT_TRUE(compareNear("rmsprop params", params.read(), pRef, kForwardTol));
    EXPECT_TRUE(compareNear("rmsprop mean square", opt.meanSquare().read<float>(count), ms, {1e-12, 1e-4}));
    EXPECT_TRUE(params.canaryIntact("rmsprop params"));
  }
}

TEST(RmsProp, EpsilonIsOutsideTheSquareRootAsInTfKeras2) {
  auto& ctx = testContext();
  // g = 1e-7 on the first step: ms = 0.1 * 1e-14 = 1e-15, sqrt(ms) = 3.16e-8.
  //   tf.keras 2.x:  lr * g / (sqrt(ms) + eps) = lr * 1e-7 / 1.316e-7 = 0.7597 lr
  //   inside root:   lr * g / sqrt(ms + eps)  = lr * 3.2e-4
  // g = 10 (the Keras documentation's example: var 10, loss var^2/2, lr 0.1): 9.683772.
  std::vector<float> p = {1.0f, 10.0f}, g = {1e-7f, 10.0f};
  cl::Buffer params = upload(ctx, p), grads = upload(ctx, g);
  RmsProp opt(ctx, 2);
  opt.step(params, grads, 0.1f);
  const auto out = params.readAll<float>();
  const double expectSmall = 1.0 - 0.1 * 1e-7 / (std::sqrt(0.1 * 1e-14) + 1e-7);
  EXPECT_NEAR(out[0], expectSmall, 1e-6);
  EXPECT_LT(out[0], 0.93f);  // an epsilon-inside update would leave 0.99997
  EXPECT_NEAR(out[1], 9.683772f, 1e-5);
}

TEST(RmsProp, StateStartsAtZeroAndResets) {
  auto& ctx = testContext();
  RmsProp opt(ctx, 5);
  EXPECT_EQ(opt.meanSquare().read<float>(5), std::vector<float>(5, 0.0f));
  cl::Buffer params = upload(ctx, std::vector<float>(5, 0.0f)), grads = upload(ctx, std::vector<float>(5, 2.0f));
  opt.step(params, grads, 1e-3f);
  EXPECT_NEAR(opt.meanSquare().read<float>(5)[4], 0.4f, 1e-6);
  opt.resetState();
  EXPECT_EQ(opt.meanSquare().read<float>(5), std::vector<float>(5, 0.0f));
}
