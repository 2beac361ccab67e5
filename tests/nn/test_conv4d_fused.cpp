// The fused forms of the separable 4D convolution (kernels/conv4d_fused.cl via FusedConv4d,
// FirstConv4dBackward and CombinedConv4d) on the device against the two ops' references in
// sequence (each of which is checked against finite differences in its own test).
// CLPS_TEST_LABEL_DEVICE
#include <gtest/gtest.h>

#include <vector>

#include "clps/nn/conv4d_fused.hpp"
#include "clps/nn/photometric_conv.hpp"
#include "clps/nn/spatial_conv.hpp"
#include "support/harness.hpp"
#include "support/ops.hpp"

using namespace clps;
using namespace clps::testing;

// The fused photometric + spatial forward against the two references in sequence, both paths
// (cin = 1: one 4D convolution with combined weights; else the ring of z rows): the model's first
// and second 4D convolutions, a non-square tile wider than the ring kernel's column block, odd
// channel counts (cout over one vector and under one) and map widths, w = 1, a smaller batch
// than built.
TEST(FusedConv4d, MatchesReference) {
  const std::vector<std::pair<nn::FusedConv4dShape, int>> cases = {
      {{1, 5, 5, 7, 1, 16, 16, true}, 1},   {{2, 3, 3, 9, 16, 16, 16, true}, 2}, {{1, 5, 13, 9, 1, 16, 16, true}, 1},
      {{1, 4, 6, 13, 3, 5, 17, false}, 1}, {{2, 3, 4, modelMapWidth(), 1, 16, 16, true}, 2},
      {{1, 4, 6, 13, 1, 5, 17, false}, 1}, {{2, 3, 3, 1, 1, 3, 5, true}, 2},
      {{1, 5, 5, modelMapWidth(), 1, 16, 16, true}, 1}, {{3, 5, 5, 9, 1, 16, 16, true}, 1},
  };
  for (const auto& [s, n] : cases) {
    expectMatchesReferences(nn::fusedConv4dCase(s, false), n);
  }
  // More than the batch it was built for, with buffers that would hold it.
  const nn::FusedConv4dShape built{3, 5, 5, 9, 1, 16, 16, true}, four{4, 5, 5, 9, 1, 16, 16, true};
  nn::FusedConv4d conv(testContext(), built);
  cl::Buffer x(testContext(), four.photometric().inputCount() * sizeof(float)),
      wo(testContext(), four.photometric().weightCount() * sizeof(float)),
      ws(testContext(), four.spatial().weightCount() * sizeof(float)),
      y(testContext(), four.spatial().outputCount() * sizeof(float));
  EXPECT_THROW(conv.forward(x, wo, ws, y, 4), clps::Error);
}

// The first 4D convolution's backward (both weight gradients from x and dy) against the
// references by the definitions (spatial backwardData into the photometric weight gradient; the
// spatial weight gradient of z = photometric(x)): the model's shape at an odd map width and at
// w = 48, a non-square tile, odd channel counts (f and cout not multiples of the vector width,
// cout over one vector), a smaller batch than built; cin other than 1 is refused.
TEST(FirstConv4dBackward, MatchesReference) {
  const std::vector<std::pair<nn::FusedConv4dShape, int>> cases = {
      {{2, 5, 5, 7, 1, 16, 16, true}, 2},  {{1, 5, 6, 9, 1, 16, 16, true}, 1},
      {{1, 4, 5, 13, 1, 5, 17, false}, 1}, {{3, 5, 5, 11, 1, 16, 16, true}, 2},
      {{1, 3, 3, 1, 1, 3, 5, false}, 1},   {{1, 5, 5, modelMapWidth(), 1, 16, 16, true}, 1},
  };
  for (const auto& [s, n] : cases) {
    expectMatchesReferences(nn::fusedConv4dCase(s, true), n);
  }
  EXPECT_THROW(nn::FirstConv4dBackward(testContext(), nn::FusedConv4dShape{1, 5, 5, 7, 3, 16, 16, true}), clps::Error);
}

// The pair at one output position as one 4D convolution, forward and backward, against the two
// ops' references in sequence: forward = spatial(photometric(x)) [+ ReLU]; with dz the spatial
// backwardData of dy, dx = photometric backwardData of dz, dwo = photometric weight gradient of
// (x, dz), dws = spatial weight gradient of (photometric(x), dy). The model's second pair (at an
// odd map width and at its own), odd channel counts (cin, f, cout unequal, not multiples of a
// vector), w = 1, a smaller batch than built; a tile (bh > 3) is refused.
TEST(CombinedConv4d, MatchesTheTwoOpsReferences) {
  const std::vector<std::pair<nn::FusedConv4dShape, int>> cases = {
      {{2, 3, 3, 7, 16, 16, 16, true}, 2}, {{1, 3, 3, 9, 5, 4, 17, false}, 1},
      {{3, 3, 3, 9, 16, 16, 16, true}, 2}, {{2, 3, 3, 1, 3, 3, 5, true}, 2},
      {{1, 3, 3, modelMapWidth(), 16, 16, 16, true}, 1},
  };
  for (const auto& [s, n] : cases) {
    expectMatchesReferences(nn::combinedConv4dCase(s, true), n);
  }
  auto& ctx = testContext();
  EXPECT_THROW(nn::CombinedConv4d(ctx, nn::FusedConv4dShape{1, 5, 5, 7, 16, 16, 16, true}), clps::Error);
  EXPECT_THROW(nn::CombinedConv4d(ctx, nn::FusedConv4dShape{1, 3, 4, 7, 16, 16, 16, true}), clps::Error);
}

// Without dx (the first pair's input needs none) the backward leaves the buffer alone.
TEST(CombinedConv4d, ASkippedInputGradientIsNotWritten) {
  auto& ctx = testContext();
  const nn::FusedConv4dShape s{1, 3, 3, 9, 16, 16, 16, true};
  nn::CombinedConv4d op(ctx, s);
  TestRng rng;
  CanaryBuffer x(ctx, s.photometric().inputCount()), dy(ctx, s.spatial().outputCount()),
      wo(ctx, s.photometric().weightCount()), ws(ctx, s.spatial().weightCount()), dwo(ctx, wo.count()),
      dws(ctx, ws.count()), dx(ctx, x.count());
  for (CanaryBuffer* b : {&x, &dy, &wo, &ws}) b->write(rng.uniformVector(b->count(), -0.25f, 0.25f));
  op.backward(x, dy, wo, ws, nullptr, dwo.buffer(), dws.buffer());
  ctx.finish();
  for (float v : dx.read()) ASSERT_EQ(v, CanaryBuffer::kSentinel);
}
