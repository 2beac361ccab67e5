// Every layer of a model through its op, from the shape the network and the benchmarks build it
// from (clps/nn/layer_shapes.hpp): the three passes on the device against the references, and the
// descriptor's FLOP against the layer table's multiply-accumulates. The configuration is the
// golden fixture's (w = 8, b = 5, f = 4, B = 3), so every layer kind and size ratio occurs.
// CLPS_TEST_LABEL_DEVICE
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "clps/nn/layer_shapes.hpp"
#include "support/harness.hpp"
#include "support/ops.hpp"

using namespace clps;
using namespace clps::nn;

namespace {

ModelConfig smallConfig() {
  ModelConfig c;
  c.w = 8, c.b = 5, c.f = 4, c.levels = 3, c.convsPerLevel = 2;
  return c;
}

// The three passes of `Op` built for shape s against the references, weights at the scale of a
// Glorot draw (1 / sqrt(fan-in)), as in the network.
template <class Op, class Shape, class Forward, class BackwardData, class BackwardWeights>
void checkPasses(const Shape& s, Forward forward, BackwardData backwardData, BackwardWeights backwardWeights) {
  const float scale = 1.f / std::sqrt(static_cast<float>(s.weightCount() / s.cout));
  clps::testing::checkPassesAgainstReferences<Op>(s, s.n, forward, backwardData, backwardWeights, scale);
}

}  // namespace

TEST(LayerShapes, EveryLayerOfTheModelMatchesItsReference) {
  const int n = 2;
  for (const auto& layer : smallConfig().layers()) {
    SCOPED_TRACE(layer.name);
    switch (layer.kind) {
      case LayerKind::PhotometricConv:
        checkPasses<PhotometricConv>(photometricConvShape(layer, n), ref::photometricConvForward,
                                     ref::photometricConvBackwardData, ref::photometricConvBackwardWeights);
        break;
      case LayerKind::SpatialConv:
        checkPasses<SpatialConv>(spatialConvShape(layer, n), ref::spatialConvForward, ref::spatialConvBackwardData,
                                 ref::spatialConvBackwardWeights);
        break;
      case LayerKind::Conv3x3:
      case LayerKind::Conv1x1:
        checkPasses<Conv2d>(conv2dShape(layer, n), ref::conv2dForward, ref::conv2dBackwardData,
                            ref::conv2dBackwardWeights);
        break;
      case LayerKind::TransposedConv3x3:
        checkPasses<TransposedConv2d>(transposedConv2dShape(layer, n), ref::transposedConv2dForward,
                                      ref::transposedConv2dBackwardData, ref::transposedConv2dBackwardWeights);
        break;
    }
  }
}

// The FLOP a benchmark divides by are the model's: 2 x the layer's multiply-accumulates per sample
// x the batch, and the weight counts those of the weights file.
TEST(LayerShapes, DescriptorsAgreeWithTheLayerTable) {
  const int n = 3;
  for (const auto& layer : ModelConfig{}.layers()) {
    SCOPED_TRACE(layer.name);
    double flops = 0;
    size_t weights = 0;
    switch (layer.kind) {
      case LayerKind::PhotometricConv:
        flops = photometricConvShape(layer, n).flops(), weights = photometricConvShape(layer, n).weightCount();
        break;
      case LayerKind::SpatialConv:
        flops = spatialConvShape(layer, n).flops(), weights = spatialConvShape(layer, n).weightCount();
        break;
      case LayerKind::Conv3x3:
      case LayerKind::Conv1x1:
        flops = conv2dShape(layer, n).flops(), weights = conv2dShape(layer, n).weightCount();
        break;
      case LayerKind::TransposedConv3x3:
        flops = transposedConv2dShape(layer, n).flops(), weights = transposedConv2dShape(layer, n).weightCount();
        break;
    }
    EXPECT_DOUBLE_EQ(flops, 2.0 * n * layer.macsPerSample());
    EXPECT_EQ(weights, layer.weightCount());
  }
  const auto layers = ModelConfig{}.layers();
  EXPECT_THROW(conv2dShape(layers.front(), 1), clps::Error);  // conv1_obs is no 2D convolution
}
