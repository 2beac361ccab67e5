// Every layer of a model through its op, from the shape the network and the benchmarks build it
// from (clps/nn/layer_shapes.hpp): the three passes on the device against the references, and the
// descriptor's FLOP against the layer table's multiply-accumulates. The configuration is the
// golden fixture's (w = 8, b = 5, f = 4, B = 3), so every layer kind and size ratio occurs.
// CLPS_TEST_LABEL_DEVICE
#include <gtest/gtest.h>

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

}  // namespace

// Weights at the scale of a Glorot draw (1 / sqrt(fan-in)), as in the network (layerCase's).
TEST(LayerShapes, EveryLayerOfTheModelMatchesItsReference) {
  const int n = 2;
  for (const auto& layer : smallConfig().layers()) {
    SCOPED_TRACE(layer.name);
    clps::testing::expectMatchesReferences(layerCase(layer, n), n);
  }
}

// Each separable 4D pair in the fused or combined form the network runs it in training.
TEST(LayerShapes, EveryPairInItsFusedFormMatchesItsReference) {
  const int n = 2;
  const auto layers = smallConfig().layers();
  size_t checked = 0;
  for (size_t i = 0; i + 1 < layers.size(); ++i) {
    if (layers[i].kind != LayerKind::PhotometricConv) continue;
    SCOPED_TRACE(layers[i].name);
    for (const OpCase& c : fusedPairCases(layers[i], layers[i + 1], n, 0, true)) {
      clps::testing::expectMatchesReferences(c, n);
      ++checked;
    }
  }
  EXPECT_EQ(checked, 2u);  // b = 5: the first pair fused, the second combined
}

// The FLOP a benchmark divides by are the model's: 2 x the layer's multiply-accumulates per sample
// x the batch for every pass, and the weight counts those of the weights file.
TEST(LayerShapes, DescriptorsAgreeWithTheLayerTable) {
  const int n = 3;
  for (const auto& layer : ModelConfig{}.layers()) {
    SCOPED_TRACE(layer.name);
    const OpCase c = layerCase(layer, n);
    for (const auto& pass : c.passes) EXPECT_DOUBLE_EQ(pass.flop, 2.0 * n * layer.macsPerSample()) << pass.name;
    EXPECT_EQ(c.input("w").count, layer.weightCount());
  }
  const auto layers = ModelConfig{}.layers();
  EXPECT_THROW(conv2dShape(layers.front(), 1), clps::Error);  // conv1_obs is no 2D convolution
}
