// Every op of the network as an OpCase (clps/nn/op_case.hpp), one function per op or form, all in
// src/nn/op_cases.cpp: what the op tests, tests/nn/test_layer_shapes.cpp and clps-bench conv2d,
// conv4d and ops check and time. Weights are drawn at the scale of a Glorot initialisation
// (1 / sqrt(fan-in)) unless weightScale > 0: float32 sums of fan-in unit-sized terms would
// otherwise exceed the absolute tolerance by rounding alone.
#pragma once

#include <cstddef>

#include "clps/nn/conv2d.hpp"
#include "clps/nn/conv4d_fused.hpp"
#include "clps/nn/image_shape.hpp"
#include "clps/nn/op_case.hpp"
#include "clps/nn/photometric_conv.hpp"
#include "clps/nn/spatial_conv.hpp"
#include "clps/nn/transposed_conv2d.hpp"

namespace clps::nn {

// The three passes of the op convention (op.hpp): forward, backward_data, backward_weights.
OpCase conv2dCase(const Conv2dShape& s, float weightScale = 0);
// conv2dCase on a context whose winograd.* entries run F(tile x tile, 3 x 3) (the bench's and the
// tests' forcing): its Winograd passes' tolerances detail::winogradTolerance of the direct ones.
OpCase winogradConv2dCase(const Conv2dShape& s, int tile, float weightScale = 0);
OpCase transposedConv2dCase(const TransposedConv2dShape& s, float weightScale = 0);
OpCase photometricConvCase(const PhotometricConvShape& s, float weightScale = 0);
OpCase spatialConvCase(const SpatialConvShape& s, float weightScale = 0);

// The separable 4D pair's fused forms (conv4d_fused.hpp): FusedConv4d's forward and, with
// `firstBackward` (cin = 1), FirstConv4dBackward's backward_first; CombinedConv4d's forward and,
// with `backward`, its backward (dx and both weight gradients).
OpCase fusedConv4dCase(const FusedConv4dShape& s, bool firstBackward, float weightScale = 0);
OpCase combinedConv4dCase(const FusedConv4dShape& s, bool backward, float weightScale = 0);

// A forward-only case of a fully-convolutional tile (batch 1), its reference on the output's first
// row only (from the input's first rows; the rows are outermost, so both are prefixes): the
// reference of a whole tile would take minutes.
OpCase tileForwardCase(const PhotometricConvShape& s);
OpCase tileForwardCase(const SpatialConvShape& s);
OpCase tileForwardCase(const FusedConv4dShape& s);

// The memory-bound ops (the unweighted layers, the heat-map head, the optimiser).
OpCase maxPoolCase(const ImageShape& in);               // forward, backward_accumulate
OpCase concatCase(const ImageShape& a, int cb);          // forward, backward_accumulate_skip
OpCase reluCase(size_t count);                           // backward
OpCase heatmapLossCase(int n, int w);                    // mse_loss_and_gradient
OpCase heatmapDecodeCase(int n, int w);                  // decode
OpCase rmspropCase(size_t count, float learningRate = 1e-3f);  // update

}  // namespace clps::nn
