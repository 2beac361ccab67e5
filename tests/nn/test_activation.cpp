// ReLU's backward (kernels/activation.cl) against its reference, in place, counts that are not
// multiples of the vector width, the kink, finite differences, canaries.
// CLPS_TEST_LABEL_DEVICE
#include "clps/nn/activation.hpp"
#include "support/ops.hpp"
#include "support/harness.hpp"

using namespace clps;
using namespace clps::nn;
using namespace clps::testing;

TEST(Relu, BackwardMatchesReference) {
  auto& ctx = testContext();
  TestRng rng;
  for (size_t count : {1u, 15u, 16u, 17u, 1000u, 65537u}) {
    SCOPED_TRACE("count " + std::to_string(count));
    auto x = rng.uniformVector(count), dy = rng.uniformVector(count);
    if (count > 2) x[1] = 0.0f;  // the kink itself: gradient 0
    const auto yRef = ref::reluForward(toDouble(x));
    Relu relu(ctx, count);
    CanaryBuffer y(ctx, count), dx(ctx, count);
    y.write(toFloat(yRef));
    cl::Buffer ddy = upload(ctx, dy);
    relu.backward(y.buffer(), ddy, dx.buffer());
    ctx.finish();
    EXPECT_TRUE(compareNear("relu backward", dx.read(), ref::reluBackward(yRef, toDouble(dy)), kBackwardTol));
    if (count > 2) {
      EXPECT_EQ(dx.read()[1], 0.0f);
    }
    EXPECT_TRUE(y.canaryIntact("relu y"));
    EXPECT_TRUE(dx.canaryIntact("relu dx"));
  }
}

TEST(Relu, InPlace) {
  auto& ctx = testContext();
  TestRng rng;
  const size_t count = 333;
  const auto x = rng.uniformVector(count), dy = rng.uniformVector(count);
  const auto yRef = ref::reluForward(toDouble(x));
  Relu relu(ctx, count);
  cl::Buffer y = upload(ctx, toFloat(yRef)), grad = upload(ctx, dy);
  relu.backward(y, grad, grad);
  EXPECT_TRUE(compareNear("relu backward in place", grad.readAll<float>(), ref::reluBackward(yRef, toDouble(dy)), kBackwardTol));
}

TEST(Relu, ReferenceBackwardMatchesFiniteDifferencesAwayFromTheKink) {
  TestRng rng;
  const auto x = distinctValues(101, 0.01, rng.engine());  // |x| >= 0.0025 > step
  const auto dy = toDouble(rng.uniformVector(x.size()));
  auto loss = [&](const std::vector<double>& xx) {
    const auto y = ref::reluForward(xx);
    double l = 0;
    for (size_t i = 0; i < y.size(); ++i) l += dy[i] * y[i];
    return l;
  };
  const auto fd = finiteDifferenceGradient(loss, x, 1e-4);
  EXPECT_TRUE(compareNear("relu reference backward vs finite differences", toFloat(ref::reluBackward(ref::reluForward(x), dy)),
                          fd, {1e-7, 1e-6}));
}
