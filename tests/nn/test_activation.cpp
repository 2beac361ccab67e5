// ReLU (kernels/activation.cl) and axpy (kernels/axpy.cl) against their references, in place,
// counts that are not multiples of the vector width, the kink, finite differences, canaries.
// CLPS_TEST_LABEL_DEVICE
#include "clps/nn/activation.hpp"
#include "support/ops.hpp"
#include "support/harness.hpp"

using namespace clps;
using namespace clps::nn;
using namespace clps::testing;

TEST(Relu, ForwardAndBackwardMatchReference) {
  auto& ctx = testContext();
  TestRng rng;
  for (size_t count : {1u, 15u, 16u, 17u, 1000u, 65537u}) {
    SCOPED_TRACE("count " + std::to_string(count));
    auto x = rng.uniformVector(count), dy = rng.uniformVector(count);
    if (count > 2) x[1] = 0.0f;  // the kink itself: gradient 0
    Relu relu(ctx, count);
    cl::Buffer dx_ = upload(ctx, x), ddy = upload(ctx, dy);
    CanaryBuffer y(ctx, count), dx(ctx, count);
    relu.forward(dx_, y.buffer());
    relu.backward(y.buffer(), ddy, dx.buffer());
    ctx.finish();
    const auto yRef = ref::reluForward(toDouble(x));
    EXPECT_TRUE(compareNear("relu forward", y.read(), yRef, kForwardTol));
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
  Relu relu(ctx, count);
  cl::Buffer buf = upload(ctx, x), grad = upload(ctx, dy);
  relu.forward(buf, buf);
  relu.backward(buf, grad, grad);
  const auto yRef = ref::reluForward(toDouble(x));
  EXPECT_TRUE(compareNear("relu forward in place", buf.readAll<float>(), yRef, kForwardTol));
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

TEST(Axpy, AddsScaledSource) {
  auto& ctx = testContext();
  TestRng rng;
  for (size_t count : {1u, 31u, 4099u}) {
    const auto a = rng.uniformVector(count), b = rng.uniformVector(count);
    CanaryBuffer dst(ctx, count);
    dst.write(a);
    cl::Buffer src = upload(ctx, b);
    Axpy axpy(ctx, count);
    axpy.run(dst.buffer(), src, 0.5f);
    std::vector<double> want(count);
    for (size_t i = 0; i < count; ++i) want[i] = a[i] + 0.5 * b[i];
    EXPECT_TRUE(compareNear("axpy", dst.read(), want, kForwardTol));
    EXPECT_TRUE(dst.canaryIntact("axpy dst"));
  }
}
