// The op shape of each layer of a model (ModelConfig::layers()) at a batch: the one description
// of a layer that the network builds its ops from (src/nn/unet4d.cpp), that clps-bench conv2d
// and conv4d time, and that tests/nn/test_layer_shapes.cpp checks against the references.
// Each throws clps::Error when the layer is of another kind.
#pragma once

#include <vector>

#include "clps/nn/conv2d.hpp"
#include "clps/nn/conv4d_fused.hpp"
#include "clps/nn/model_config.hpp"
#include "clps/nn/op_case.hpp"
#include "clps/nn/photometric_conv.hpp"
#include "clps/nn/spatial_conv.hpp"
#include "clps/nn/transposed_conv2d.hpp"

namespace clps::nn {

// Conv3x3, Conv1x1: [n][outSize][outSize][cin] -> [n][outSize][outSize][cout].
Conv2dShape conv2dShape(const LayerSpec& layer, int n);
// TransposedConv3x3: [n][outSize/2][outSize/2][cin] -> [n][outSize][outSize][cout].
TransposedConv2dShape transposedConv2dShape(const LayerSpec& layer, int n);
// The 4D front's layers over a side x side neighbourhood grid (side 0: the layer's own, spatialIn
// of a patch; a fully-convolutional tile passes its own).
PhotometricConvShape photometricConvShape(const LayerSpec& layer, int n, int side = 0);
SpatialConvShape spatialConvShape(const LayerSpec& layer, int n, int side = 0);
// One (conv{k}_obs, conv{k}_spatial) pair as the fused op runs it (clps/nn/conv4d_fused.hpp).
FusedConv4dShape fusedConv4dShape(const LayerSpec& photometric, const LayerSpec& spatial, int n, int side = 0);

// A layer as its op's case (clps/nn/op_cases.hpp) at that shape: what the op tests' checker and
// clps-bench check and time, for a layer of any kind.
OpCase layerCase(const LayerSpec& layer, int n, int side = 0);
// A separable 4D pair in the form the network runs it (Front4d::pairForm): the fused forward
// (and, in training, the first pair's backward), the combined form (forward and, in training,
// backward), or none for a pair that runs as its two ops (their layerCase).
std::vector<OpCase> fusedPairCases(const LayerSpec& photometric, const LayerSpec& spatial, int n, int side, bool training);

}  // namespace clps::nn
