// The photometric convolution (3x3 'same' over the observation-map axes) on the device against its
// scalar reference, and the reference's backward against central finite differences.
// CLPS_TEST_LABEL_DEVICE
#include <gtest/gtest.h>

#include <vector>

#include "clps/nn/photometric_conv.hpp"
#include "support/harness.hpp"
#include "support/ops.hpp"

using namespace clps;
using namespace clps::nn;
using namespace clps::testing;

namespace {

// The three passes at batch `n` of a PhotometricConv built for `built` against the references,
// with canaries (expectMatchesReferences; Glorot-scale weights keep the sums of
// 9 x planes x cin products within the tolerances).
void checkAgainstReference(const PhotometricConvShape& built, int n) {
  expectMatchesReferences(nn::photometricConvCase(built), n);
}

}  // namespace

// conv1_obs: Cin = 1, odd map widths, batch 1 (widths not multiples of the cells per work-item).
TEST(PhotometricConv, FirstLayerShapesMatchReference) {
  for (int w : {7, 9, 13}) checkAgainstReference({1, 1, 1, w, 1, 16}, 1);
  checkAgainstReference({2, 3, 3, 9, 1, 16}, 2);
}

// conv2_obs: 16 -> 16, including the model's map width (interior and edge blocks).
TEST(PhotometricConv, SixteenChannelShapesMatchReference) {
  checkAgainstReference({1, 3, 3, 7, 16, 16}, 1);
  // The model's w = 48; 24 on the simulator (Oclgrind): still interior and edge blocks.
  checkAgainstReference({2, 1, 2, modelMapWidth(), 16, 16}, 2);
}

// Channel counts that are not multiples of any vector width, non-square spatial extents.
TEST(PhotometricConv, OddChannelCountsMatchReference) {
  checkAgainstReference({1, 4, 6, 7, 3, 5}, 1);
  checkAgainstReference({2, 2, 1, 9, 5, 3}, 2);
  checkAgainstReference({1, 1, 1, 13, 17, 17}, 1);
  checkAgainstReference({1, 1, 2, 9, 16, 1}, 1);  // the transposed problem of conv1_obs
}

// Built for a batch of 3, called with 1 and 2: smaller batches must not touch the rest.
TEST(PhotometricConv, SmallerBatchThanBuilt) {
  checkAgainstReference({3, 2, 2, 9, 16, 16}, 1);
  checkAgainstReference({3, 2, 2, 9, 16, 16}, 2);
}

// Stacked input planes (CombinedConv4d's 9 neighbourhood maps as 9 x cin channels): the forward
// and weight gradient read them in place, backwardData writes them; with the fused ReLU. Channel
// counts a vector spans two planes of (cin = 5, 3 with 8- and 4-lane vectors: stored lane by
// lane), the model's 16 at its map width, a smaller batch than built.
TEST(PhotometricConv, StackedPlanesMatchReference) {
  checkAgainstReference({2, 1, 1, 7, 16, 16, 9, true}, 2);
  checkAgainstReference({1, 1, 2, 9, 5, 3, 9, false}, 1);
  checkAgainstReference({1, 2, 1, 5, 3, 17, 2, true}, 1);
  checkAgainstReference({3, 1, 1, 9, 16, 16, 9, true}, 2);
  checkAgainstReference({1, 1, 1, modelMapWidth(), 16, 16, 9, true}, 1);
}

// The reference backward against central finite differences of L = <conv(x, w), g> in double.
TEST(PhotometricConvReference, BackwardMatchesFiniteDifferences) {
  TestRng rng;
  const PhotometricConvShape s{1, 1, 2, 4, 2, 3};
  expectBackwardMatchesFiniteDifferences(s, randomConvOperands(s, rng), 1e-4, 1e-8, 0);
}

// The same with stacked input planes, and with the ReLU (the backward passes take d loss / d
// pre-ReLU: the forward without ReLU is their function).
TEST(PhotometricConvReference, StackedPlanesBackwardMatchesFiniteDifferences) {
  TestRng rng;
  PhotometricConvShape s{2, 1, 1, 4, 2, 3, 3, false};
  const ConvOperands o = randomConvOperands(s, rng);
  expectBackwardMatchesFiniteDifferences(s, o, 1e-4, 1e-8, 0);
  // The ReLU clamps the forward output and only that.
  const auto linear = nn::ref::conv(nn::ConvPass::Forward, s, o.x, o.w);
  s.relu = true;
  const auto clamped = nn::ref::conv(nn::ConvPass::Forward, s, o.x, o.w);
  size_t negatives = 0;
  for (size_t i = 0; i < linear.size(); ++i) {
    EXPECT_EQ(clamped[i], linear[i] < 0 ? 0.0 : linear[i]) << "y[" << i << "]";
    negatives += linear[i] < 0;
  }
  EXPECT_GT(negatives, 0u);
}

TEST(PhotometricConv, BadShapesAndBuffersAreClearErrors) {
  auto& ctx = testContext();
  EXPECT_THROW(PhotometricConv(ctx, {0, 1, 1, 8, 1, 16}), clps::Error);
  EXPECT_THROW(PhotometricConv(ctx, {1, 1, 1, 8, 0, 16}), clps::Error);
  EXPECT_THROW(PhotometricConv(ctx, {1, 1, 1, 8, 16, 16, 0}), clps::Error);
  PhotometricConv conv(ctx, {2, 1, 1, 8, 1, 16});
  expectPassBufferErrors(ctx, conv);
}
