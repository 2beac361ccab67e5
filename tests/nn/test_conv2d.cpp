// The U-Net's 2D convolution (kernels/conv2d.cl via clps::nn::Conv2d): the reference backward
// against central finite differences, then forward / backwardData / backwardWeights on the device
// against the reference, on sizes that are not multiples of any tile or vector width, batch 1,
// Cout = 1, with canaries after every output.
// CLPS_TEST_LABEL_DEVICE
#include <algorithm>
#include <cmath>
#include <vector>

#include "clps/nn/conv2d.hpp"
#include "support/ops.hpp"
#include "support/harness.hpp"

using namespace clps;
using namespace clps::nn;
using namespace clps::testing;

TEST(Conv2dReference, BackwardMatchesFiniteDifferences) {
  TestRng rng;
  for (int kernel : {3, 1}) {
    SCOPED_TRACE("kernel " + std::to_string(kernel));
    const Conv2dShape s{2, 4, 3, 3, 2, kernel, false};
    const auto x = toDouble(rng.uniformVector(s.inputCount()));
    const auto w = toDouble(rng.uniformVector(s.weightCount()));
    const auto g = toDouble(rng.uniformVector(s.outputCount()));
    expectAllNear(ref::conv2dBackwardData(s, g, w),
                finiteDifferenceGradient([&](const std::vector<double>& v) { return ref::conv2dForward(s, v, w); }, x, g, 1e-5),
                1e-7, 1e-7, "d/dx");
    expectAllNear(ref::conv2dBackwardWeights(s, x, g),
                finiteDifferenceGradient([&](const std::vector<double>& v) { return ref::conv2dForward(s, x, v); }, w, g, 1e-5),
                1e-7, 1e-7, "d/dw");
  }
}

TEST(Conv2dReference, ZeroPaddingAndReluOnAKnownCase) {
  // 1 x 3 x 3 x 1 image of ones, all-ones 3x3 kernel: each output counts its in-image neighbours.
  const Conv2dShape s{1, 3, 3, 1, 1, 3, false};
  const auto y = ref::conv2dForward(s, std::vector<double>(9, 1.0), std::vector<double>(9, 1.0));
  EXPECT_EQ(y, (std::vector<double>{4, 6, 4, 6, 9, 6, 4, 6, 4}));
  Conv2dShape r = s;
  r.relu = true;
  EXPECT_EQ(ref::conv2dForward(r, std::vector<double>(9, 1.0), std::vector<double>(9, -1.0)),
            std::vector<double>(9, 0.0));
}

TEST(Conv2dDevice, OddSizesAndChannelCounts) {
  TestRng rng;
  for (const Conv2dShape& s : {Conv2dShape{1, 7, 5, 3, 17, 3, true}, Conv2dShape{2, 13, 11, 17, 33, 3, false},
                               Conv2dShape{1, 5, 7, 33, 1, 3, false}, Conv2dShape{1, 3, 2, 5, 9, 3, true},
                               Conv2dShape{1, 1, 1, 2, 3, 3, false}, Conv2dShape{2, 3, 29, 4, 20, 3, false},
                               Conv2dShape{1, 5, 7, 40, 12, 3, false}})
    expectMatchesReferences(conv2dCase(s), s.n, &rng);
}

TEST(Conv2dDevice, UNetLikeShapes) {
  TestRng rng;
  // On the simulator (Oclgrind) the same tilings at fewer channels and images: a tenth of the work.
  const std::vector<Conv2dShape> shapes =
      onSimulator() ? std::vector<Conv2dShape>{{1, 6, 6, 64, 32, 3, true}, {2, 12, 12, 32, 16, 3, true},
                                               {1, 8, 24, 16, 16, 3, false}}
                    : std::vector<Conv2dShape>{{2, 6, 6, 128, 128, 3, true}, {3, 12, 12, 64, 32, 3, true},
                                               {2, 8, 24, 16, 16, 3, false}, {1, 6, 6, 256, 128, 3, false}};
  for (const Conv2dShape& s : shapes) expectMatchesReferences(conv2dCase(s), s.n, &rng);
}

TEST(Conv2dDevice, OneByOne) {
  TestRng rng;
  for (const Conv2dShape& s : {Conv2dShape{2, 9, 7, 16, 1, 1, false}, Conv2dShape{1, 5, 5, 20, 19, 1, true}})
    expectMatchesReferences(conv2dCase(s), s.n, &rng);
}

TEST(Conv2dDevice, SmallerBatchThanBuiltFor) {
  TestRng rng;
  expectMatchesReferences(conv2dCase(Conv2dShape{5, 7, 9, 16, 16, 3, false}), 2, &rng);
  expectMatchesReferences(conv2dCase(Conv2dShape{4, 6, 6, 32, 16, 3, false}), 1, &rng);
}

TEST(Conv2dDevice, BadShapesAndBuffersAreClearErrors) {
  auto& ctx = testContext();
  EXPECT_THROW(Conv2d(ctx, Conv2dShape{1, 4, 4, 0, 4, 3, false}), Error);
  EXPECT_THROW(Conv2d(ctx, Conv2dShape{1, 4, 4, 4, 300, 3, false}), Error);
  EXPECT_THROW(Conv2d(ctx, Conv2dShape{1, 4, 4, 4, 4, 5, false}), Error);
  const Conv2dShape s{2, 4, 4, 4, 4, 3, false};
  Conv2d conv(ctx, s);
  cl::Buffer x(ctx, s.inputCount() * sizeof(float)), w(ctx, s.weightCount() * sizeof(float));
  cl::Buffer small(ctx, (s.outputCount() - 1) * sizeof(float));
  try {
    conv.forward(x, w, small);
    FAIL() << "a too small output buffer was accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("buffer y holds"), std::string::npos) << e.what();  // the parameter's name
  }
  cl::Buffer y(ctx, s.outputCount() * sizeof(float));
  EXPECT_THROW(conv.forward(x, w, y, 3), Error);  // more than the batch it was built for
}

// Training must be bit-reproducible: tiles that run past the image width are shifted back
// and overlap, so two work-groups compute and store the same output pixel. Both must store the
// same bits, whatever the pixel's place in its tile; else the value kept depends on which
// work-group writes last, which PoCL's thread timing decides. Every pixel is checked against the
// kernel's own accumulation order (taps kx = 0, 1, 2 per input channel, per row ky; a tap past
// the image edge reads the pixel itself with a zero weight) replayed with std::fma: bitwise.
TEST(Conv2dDevice, EveryPixelGetsTheSameBitsWhateverItsTile) {
  // The direct kernel's accumulation order (Winograd's is another: tests/nn/test_winograd.cpp).
  cl::Context ctx(testContext().device(), cl::convAlgorithmOverrides("direct"));
  TestRng rng;
  for (const Conv2dShape s : {Conv2dShape{4, 8, 8, 8, 8, 3, false}, Conv2dShape{3, 8, 8, 4, 8, 3, false},
                              Conv2dShape{2, 11, 13, 16, 16, 3, false}, Conv2dShape{2, 7, 10, 8, 32, 3, false}}) {
    SCOPED_TRACE(s.describe());
    const auto x = rng.uniformVector(s.inputCount()), w = rng.uniformVector(s.weightCount(), -0.3f, 0.3f);
    cl::Buffer y(ctx, s.outputCount() * 4);
    Conv2d(ctx, s).forward(upload(ctx, x), upload(ctx, w), y);
    // Output element i = ((n * H + r) * W + c) * Cout + co.
    EXPECT_EQ(bitMismatches(y.readAll<float>(), [&](size_t i) {
                const int co = int(i % s.cout), c = int(i / s.cout % s.w), r = int(i / s.cout / s.w % s.h);
                const size_t n = i / s.cout / s.w / s.h;
                float acc = 0.0f;
                for (int ky = 0; ky < 3; ++ky) {
                  const int rr = r + ky - 1;
                  if (rr < 0 || rr >= s.h) continue;
                  for (int ci = 0; ci < s.cin; ++ci)
                    for (int kx = 0; kx < 3; ++kx) {
                      const int cc = c + kx - 1;
                      const bool inside = cc >= 0 && cc < s.w;
                      const float xv = x[((n * s.h + rr) * s.w + (inside ? cc : c)) * s.cin + ci];
                      const float wv = w[((size_t(ky) * 3 + kx) * s.cin + ci) * s.cout + co];
                      acc = std::fma(xv, inside ? wv : wv * 0.0f, acc);
                    }
                }
                return acc;
              }),
              0u);
  }
}

// The decoder's joins in inference: the forward pass reading its input as two tensors equals, bit
// for bit, the one-input forward on their channel concatenation (the same taps in the same order),
// and the reference within the forward tolerance; nothing is written past the output.
TEST(Conv2dDevice, TwoInputsGiveTheConvolutionOfTheirConcatenation) {
  auto& ctx = testContext();
  TestRng rng;
  struct Case {
    Conv2dShape joined;
    int first;
  };
  const std::vector<Case> cases =
      onSimulator() ? std::vector<Case>{{{2, 6, 6, 32, 16, 3, true}, 16}, {{1, 7, 5, 17, 9, 3, false}, 5}}
                    : std::vector<Case>{{{2, 6, 6, 128, 64, 3, true}, 64}, {{3, 12, 12, 64, 32, 3, true}, 32},
                                        {{2, 24, 24, 32, 16, 3, true}, 16}, {{1, 7, 5, 17, 9, 3, false}, 5},
                                        {{2, 5, 13, 24, 12, 3, false}, 16}};
  for (const auto& [joined, first] : cases) {
    Conv2dShape split = joined;
    split.firstInputChannels = first;
    SCOPED_TRACE(split.describe());
    const size_t pixels = size_t(joined.n) * joined.h * joined.w;
    const int second = joined.cin - first;
    const auto x1 = rng.uniformVector(pixels * first), x2 = rng.uniformVector(pixels * second);
    const auto w = rng.uniformVector(joined.weightCount(), -0.3f, 0.3f);
    std::vector<float> x(pixels * joined.cin);  // x1 ++ x2 along the channels
    for (size_t p = 0; p < pixels; ++p) {
      std::copy_n(x1.begin() + p * first, first, x.begin() + p * joined.cin);
      std::copy_n(x2.begin() + p * second, second, x.begin() + p * joined.cin + first);
    }
    CanaryBuffer y(ctx, joined.outputCount());
    Conv2d(ctx, split).forward(upload(ctx, x1), upload(ctx, x2), upload(ctx, w), y.buffer());
    EXPECT_TRUE(y.canaryIntact("y"));
    cl::Buffer yJoined(ctx, joined.outputCount() * sizeof(float));
    Conv2d(ctx, joined).forward(upload(ctx, x), upload(ctx, w), yJoined);
    const auto got = y.read(), oneInput = yJoined.readAll<float>();
    EXPECT_EQ(bitMismatches(got, [&](size_t i) { return oneInput[i]; }), 0u);
    EXPECT_TRUE(compareNear("two-input forward", got, ref::conv2dForward(joined, toDouble(x), toDouble(w)), kForwardTol));
  }
}

TEST(Conv2dDevice, TwoInputShapesAreForwardOnlyAndCheckTheirBuffers) {
  auto& ctx = testContext();
  Conv2dShape s{2, 4, 4, 8, 4, 3, false};
  s.firstInputChannels = 8;
  EXPECT_THROW(Conv2d(ctx, s), Error);  // no second input left
  s.firstInputChannels = 3;
  s.kernel = 1;
  EXPECT_THROW(Conv2d(ctx, s), Error);
  s.kernel = 3;
  Conv2d conv(ctx, s);
  const size_t pixels = 2 * 4 * 4;
  cl::Buffer x1(ctx, pixels * 3 * sizeof(float)), x2(ctx, pixels * 5 * sizeof(float)), small(ctx, pixels * 4 * sizeof(float));
  cl::Buffer w(ctx, s.weightCount() * sizeof(float)), y(ctx, s.outputCount() * sizeof(float));
  try {
    conv.forward(x1, small, w, y);
    FAIL() << "a too small second input was accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("buffer x2 holds"), std::string::npos) << e.what();
  }
  EXPECT_THROW(conv.forward(x1, w, y), Error);  // one input for a two-input shape
  EXPECT_THROW(conv.backwardData(y, w, x1), Error);
  EXPECT_THROW(conv.backwardWeights(x1, y, w), Error);
  EXPECT_EQ(s.describe(), "n2 4x4 3+5->4 k3");
}
