// The spatial convolution (3x3 'valid' over the spatial axes, fused ReLU) on the device against
// its scalar reference, and the reference's backward against central finite differences.
// CLPS_TEST_LABEL_DEVICE
#include <gtest/gtest.h>

#include <vector>

#include "clps/nn/spatial_conv.hpp"
#include "support/harness.hpp"
#include "support/ops.hpp"

using namespace clps;
using namespace clps::nn;
using namespace clps::testing;

namespace {

void checkAgainstReference(const SpatialConvShape& built, int n) {
  const auto check = expectMatchesReferences(nn::spatialConvCase(built), n);
  if (built.relu) {  // the reference really clamps (else the forward check proves nothing about ReLU)
    const auto& yRef = check.output("forward").reference;
    size_t zeros = 0;
    for (double v : yRef) zeros += v == 0.0;
    EXPECT_GT(zeros, yRef.size() / 4);
  }
}

}  // namespace

// The model's two spatial convolutions (5x5 -> 3x3 and 3x3 -> 1x1) at odd map widths, batch 1.
TEST(SpatialConv, ModelShapesMatchReference) {
  checkAgainstReference({1, 5, 5, 7, 16, 16, true}, 1);
  checkAgainstReference({1, 3, 3, 9, 16, 16, true}, 1);
  checkAgainstReference({2, 5, 5, 13, 16, 16, false}, 2);
  checkAgainstReference({1, 3, 3, modelMapWidth(), 16, 16, true}, 1);
}

// Non-square spatial extents (inference's fully-convolutional tiles) and odd channel counts.
TEST(SpatialConv, NonSquareAndOddChannelsMatchReference) {
  checkAgainstReference({1, 4, 6, 7, 3, 5, false}, 1);
  checkAgainstReference({2, 6, 4, 9, 5, 3, true}, 2);
  checkAgainstReference({1, 3, 5, 13, 17, 17, false}, 1);
  checkAgainstReference({1, 3, 3, 7, 1, 16, true}, 1);
  checkAgainstReference({1, 3, 3, 9, 16, 1, false}, 1);
}

// Rows wider than a work-item's column block (forward 9 columns, backwardData 11: blocks of 4,
// the last shifted back) and maps with fewer cells than a work-item's cell block.
TEST(SpatialConv, ColumnBlocksAndTinyMapsMatchReference) {
  checkAgainstReference({1, 12, 11, 5, 16, 16, true}, 1);
  checkAgainstReference({2, 4, 9, 3, 7, 20, false}, 2);
  checkAgainstReference({1, 5, 5, 1, 16, 16, false}, 1);
  checkAgainstReference({2, 3, 3, 2, 16, 16, true}, 2);
}

TEST(SpatialConv, SmallerBatchThanBuilt) {
  checkAgainstReference({3, 5, 5, 7, 16, 16, true}, 1);
  checkAgainstReference({3, 5, 5, 7, 16, 16, true}, 2);
}

// The reference backward (w.r.t. the pre-ReLU output, so without ReLU) against central finite
// differences of L = <conv(x, w), g> in double.
TEST(SpatialConvReference, BackwardMatchesFiniteDifferences) {
  TestRng rng;
  const SpatialConvShape s{2, 4, 5, 2, 2, 3, false};
  expectBackwardMatchesFiniteDifferences(s, randomConvOperands(s, rng), 1e-4, 1e-8, 0);
}

TEST(SpatialConv, BadShapesAndBuffersAreClearErrors) {
  auto& ctx = testContext();
  EXPECT_THROW(SpatialConv(ctx, {1, 2, 5, 8, 16, 16, false}), clps::Error);  // 'valid' 3x3 needs >= 3
  EXPECT_THROW(SpatialConv(ctx, {1, 5, 5, 8, 16, 0, false}), clps::Error);
  SpatialConv conv(ctx, {2, 3, 3, 8, 16, 16, true});
  expectPassBufferErrors(ctx, conv);
}
