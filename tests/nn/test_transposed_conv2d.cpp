// The decoder's transposed convolution (3x3, stride 2, Keras 'same'; clps::nn::TransposedConv2d):
// its index map is the adjoint of TensorFlow's stride-2 'same' conv2d, the reference backward
// agrees with finite differences, and the device passes agree with the reference on odd sizes,
// batch 1 and channel counts that are not multiples of any vector width, with canaries.
// CLPS_TEST_LABEL_DEVICE
#include <cmath>
#include <vector>

#include "clps/nn/transposed_conv2d.hpp"
#include "support/ops.hpp"
#include "support/harness.hpp"

using namespace clps;
using namespace clps::nn;
using namespace clps::testing;

namespace {

// TensorFlow's conv2d(stride 2, padding 'SAME') of y [n][Hin][Win][cout] with kernel
// k[ky][kx][cout][cin] (written from TF's definition, independently of our op): output size
// ceil(Hin / 2), pad_total = max((Ho - 1) * 2 + 3 - Hin, 0), pad_top = pad_total / 2.
std::vector<double> tfConvStride2Same(int n, int Hin, int Win, int cout, int cin, const std::vector<double>& y,
                                      const std::vector<double>& k) {
  const int Ho = (Hin + 1) / 2, Wo = (Win + 1) / 2;
  const int padTop = std::max((Ho - 1) * 2 + 3 - Hin, 0) / 2, padLeft = std::max((Wo - 1) * 2 + 3 - Win, 0) / 2;
  std::vector<double> out(size_t(n) * Ho * Wo * cin, 0.0);
  for (int b = 0; b < n; ++b)
    for (int i = 0; i < Ho; ++i)
      for (int j = 0; j < Wo; ++j)
        for (int ky = 0; ky < 3; ++ky)
          for (int kx = 0; kx < 3; ++kx) {
            const int yy = 2 * i + ky - padTop, xx = 2 * j + kx - padLeft;
            if (yy < 0 || yy >= Hin || xx < 0 || xx >= Win) continue;
            for (int c = 0; c < cout; ++c)
              for (int d = 0; d < cin; ++d)
                out[((size_t(b) * Ho + i) * Wo + j) * cin + d] +=
                    y[((size_t(b) * Hin + yy) * Win + xx) * cout + c] * k[((ky * 3 + kx) * cout + c) * cin + d];
          }
  return out;
}

}  // namespace

// Keras' Conv2DTranspose 'same' is, by TensorFlow's definition, the input gradient of conv2d
// stride 2 'same' on the 2H x 2W output: <tconv(x), y> = <x, conv(y)> for all x, y, with Keras'
// kernel kk[ky][kx][co][ci] = w[ky][kx][ci][co].
TEST(TransposedConv2dReference, IsTheAdjointOfTensorFlowsStride2SameConv) {
  TestRng rng;
  for (const TransposedConv2dShape& s : {TransposedConv2dShape{2, 3, 4, 2, 3, false}, TransposedConv2dShape{1, 5, 1, 1, 2, false}}) {
    SCOPED_TRACE(s.describe());
    const auto x = toDouble(rng.uniformVector(s.inputCount()));
    const auto w = toDouble(rng.uniformVector(s.weightCount()));
    const auto y = toDouble(rng.uniformVector(s.outputCount()));
    std::vector<double> kk(w.size());
    for (int t = 0; t < 9; ++t)
      for (int ci = 0; ci < s.cin; ++ci)
        for (int co = 0; co < s.cout; ++co)
          kk[(t * s.cout + co) * s.cin + ci] = w[(t * s.cin + ci) * s.cout + co];
    const double lhs = dot(ref::conv(ConvPass::Forward, s, x, w), y);
    const double rhs = dot(x, tfConvStride2Same(s.n, 2 * s.h, 2 * s.w, s.cout, s.cin, y, kk));
    EXPECT_NEAR(lhs, rhs, 1e-10 * (1 + std::abs(rhs)));
  }
}

TEST(TransposedConv2dReference, KnownIndexMap) {
  // One input pixel of value 1, one channel, weight w[ky][kx] = 10*ky + kx + 1: output (2i+ky, 2j+kx).
  const TransposedConv2dShape s{1, 2, 2, 1, 1, false};
  std::vector<double> x(4, 0.0), w(9);
  for (int t = 0; t < 9; ++t) w[t] = 10 * (t / 3) + t % 3 + 1;
  x[0] = 1;  // (i, j) = (0, 0): lands at rows 0..2, columns 0..2
  auto y = ref::conv(ConvPass::Forward, s, x, w);
  for (int oy = 0; oy < 4; ++oy)
    for (int ox = 0; ox < 4; ++ox) EXPECT_EQ(y[oy * 4 + ox], oy < 3 && ox < 3 ? w[oy * 3 + ox] : 0.0);
  x[0] = 0, x[3] = 1;  // (1, 1): rows/columns 2..4, of which 4 is cropped
  y = ref::conv(ConvPass::Forward, s, x, w);
  for (int oy = 0; oy < 4; ++oy)
    for (int ox = 0; ox < 4; ++ox)
      EXPECT_EQ(y[oy * 4 + ox], oy >= 2 && ox >= 2 ? w[(oy - 2) * 3 + (ox - 2)] : 0.0);
}

TEST(TransposedConv2dReference, BackwardMatchesFiniteDifferences) {
  TestRng rng;
  const TransposedConv2dShape s{2, 3, 2, 3, 2, false};
  expectBackwardMatchesFiniteDifferences(s, randomConvOperands(s, rng), 1e-5, 1e-7, 1e-7);
}

TEST(TransposedConv2dDevice, OddSizesAndChannelCounts) {
  TestRng rng;
  for (const TransposedConv2dShape& s :
       {TransposedConv2dShape{1, 3, 5, 3, 17, true}, TransposedConv2dShape{2, 7, 5, 17, 33, false},
        TransposedConv2dShape{1, 1, 1, 2, 1, false}, TransposedConv2dShape{2, 4, 7, 33, 3, true},
        TransposedConv2dShape{1, 2, 13, 9, 8, false}, TransposedConv2dShape{1, 2, 29, 5, 20, false},
        TransposedConv2dShape{1, 4, 5, 37, 10, false}})
    expectMatchesReferences(transposedConv2dCase(s), s.n, &rng);
}

TEST(TransposedConv2dDevice, UNetLikeShapes) {
  TestRng rng;
  // On the simulator (Oclgrind) the same tilings at fewer channels and images.
  const std::vector<TransposedConv2dShape> shapes =
      onSimulator()
          ? std::vector<TransposedConv2dShape>{{1, 6, 6, 64, 32, true}, {1, 12, 12, 32, 16, true},
                                               {1, 12, 12, 16, 16, true}}
          : std::vector<TransposedConv2dShape>{{2, 6, 6, 128, 64, true}, {2, 12, 12, 64, 32, true},
                                               {1, 24, 24, 32, 16, true}};
  for (const TransposedConv2dShape& s : shapes) expectMatchesReferences(transposedConv2dCase(s), s.n, &rng);
}

TEST(TransposedConv2dDevice, SmallerBatchThanBuiltFor) {
  TestRng rng;
  expectMatchesReferences(transposedConv2dCase(TransposedConv2dShape{4, 5, 6, 16, 16, false}), 3, &rng);
}

TEST(TransposedConv2dDevice, BadShapesAndBuffersAreClearErrors) {
  auto& ctx = testContext();
  EXPECT_THROW(TransposedConv2d(ctx, TransposedConv2dShape{0, 4, 4, 4, 4, false}), Error);
  EXPECT_THROW(TransposedConv2d(ctx, TransposedConv2dShape{1, 4, 4, 257, 4, false}), Error);
  const TransposedConv2dShape s{1, 3, 3, 4, 4, false};
  TransposedConv2d conv(ctx, s);
  cl::Buffer x(ctx, s.inputCount() * sizeof(float)), w(ctx, s.weightCount() * sizeof(float));
  cl::Buffer small(ctx, (s.outputCount() - 1) * sizeof(float));
  EXPECT_THROW(conv.forward(x, w, small), Error);
  EXPECT_THROW(conv.backwardData(small, w, x), Error);
}

// As Conv2dDevice.EveryPixelGetsTheSameBitsWhateverItsTile, for backwardData, whose
// column tiles overlap likewise: every pixel's sum in the kernel's own order (per row ky, per
// output channel, taps kx = 0, 1, 2; the tap past the right edge reads column 2j with a zero
// weight), replayed with std::fma, bitwise.
TEST(TransposedConv2dDevice, BackwardDataGivesEveryPixelTheSameBitsWhateverItsTile) {
  auto& ctx = testContext();
  TestRng rng;
  for (const TransposedConv2dShape s : {TransposedConv2dShape{4, 4, 4, 16, 8, false}, TransposedConv2dShape{2, 5, 7, 8, 8, false},
                                        TransposedConv2dShape{2, 3, 11, 32, 16, false}}) {
    SCOPED_TRACE(std::to_string(s.h) + "x" + std::to_string(s.w) + " " + std::to_string(s.cin) + "->" + std::to_string(s.cout));
    const int Ho = 2 * s.h, Wo = 2 * s.w;
    const auto g = rng.uniformVector(s.outputCount()), w = rng.uniformVector(s.weightCount(), -0.3f, 0.3f);
    cl::Buffer d(ctx, s.inputCount() * 4);
    TransposedConv2d(ctx, s).backwardData(upload(ctx, g), upload(ctx, w), d);
    // dIn element i = ((n * H + row) * W + j) * Cin + ci.
    EXPECT_EQ(bitMismatches(d.readAll<float>(), [&](size_t i) {
                const int ci = int(i % s.cin), j = int(i / s.cin % s.w), row = int(i / s.cin / s.w % s.h);
                const size_t n = i / s.cin / s.w / s.h;
                float acc = 0.0f;
                for (int ky = 0; ky < 3; ++ky) {
                  const int oy = 2 * row + ky;
                  if (oy >= Ho) continue;
                  for (int co = 0; co < s.cout; ++co)
                    for (int kx = 0; kx < 3; ++kx) {
                      const bool inside = 2 * j + kx < Wo;
                      const float gv = g[((n * Ho + oy) * Wo + (inside ? 2 * j + kx : 2 * j)) * s.cout + co];
                      const float wv = w[((size_t(ky) * 3 + kx) * s.cin + ci) * s.cout + co];
                      acc = std::fma(gv, inside ? wv : wv * 0.0f, acc);
                    }
                }
                return acc;
              }),
              0u);
  }
}
