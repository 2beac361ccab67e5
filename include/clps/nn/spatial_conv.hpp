// Spatial convolution (conv_spatial, the second half of a separable 4D convolution): a 3x3
// 'valid' convolution over the two spatial axes of a 4D tensor (bh x bw -> (bh-2) x (bw-2)), with
// the weights shared over the w x w observation-map cells, and an optional fused ReLU on the
// forward output. No bias. Kernels: kernels/spatial_conv.cl.
//
//   x  [n][bh][bw][w][w][cin]          (docs/kernels.md: channel-last)
//   y  [n][bh-2][bw-2][w][w][cout]
//   weights [3][3][cin][cout]
// The backward passes take the gradient w.r.t. the pre-ReLU output (the model applies ReLU's
// backward itself).
#pragma once

#include <vector>

#include "clps/nn/photometric_conv.hpp"
#include "clps/nn/op.hpp"
#include "clps/runtime/context.hpp"

namespace clps::nn {

struct SpatialConvShape {
  int n = 1;   // batch (the largest a SpatialConv built for this shape accepts)
  int bh = 3;  // input spatial rows (>= 3)
  int bw = 3;  // input spatial columns (>= 3)
  int w = 48;  // observation-map width
  int cin = 16;
  int cout = 16;
  bool relu = false;  // forward output max(0, .)

  int oh() const { return bh - 2; }
  int ow() const { return bw - 2; }
  size_t cells() const { return static_cast<size_t>(w) * w; }
  size_t inputCount() const { return static_cast<size_t>(n) * bh * bw * cells() * cin; }
  size_t outputCount() const { return static_cast<size_t>(n) * oh() * ow() * cells() * cout; }
  size_t weightCount() const { return 9u * cin * cout; }
  // Multiply-adds x 2 of one pass (the same count for forward, backwardData, backwardWeights).
  double flops() const { return 2.0 * n * oh() * ow() * cells() * 9 * cin * cout; }
  // Compulsory traffic of one pass: input, output and weights once each.
  double bytes() const { return 4.0 * (inputCount() + outputCount() + weightCount()); }
  void validate() const;  // throws clps::Error naming the bad field
};

class SpatialConv {
 public:
  using Shape = SpatialConvShape;
  SpatialConv(cl::Context& ctx, const Shape& shape);

  const Shape& shape() const { return shape_; }

  // The passes of the op convention (clps/nn/op.hpp): enqueued, outputs overwritten, batch `n`.
  // y = [relu](conv(x, weights)).
  void forward(const cl::Buffer& x, const cl::Buffer& weights, cl::Buffer& y, int n = kBuiltBatch);
  // dx = gradient w.r.t. x given dy, the gradient w.r.t. the pre-ReLU output.
  void backwardData(const cl::Buffer& dy, const cl::Buffer& weights, cl::Buffer& dx, int n = kBuiltBatch);
  // dweights = gradient w.r.t. the weights given the forward input x and the pre-ReLU dy.
  void backwardWeights(const cl::Buffer& x, const cl::Buffer& dy, cl::Buffer& dweights, int n = kBuiltBatch);

 private:
  cl::Context& ctx_;
  Shape shape_;
  int vecForward_ = 16, vecBackward_ = 16;
  int unitsPerSample_ = 1, maxSlabs_ = 1;
  cl::Kernel packForward_, convForward_, packTransposed_, convBackward_, gradPartial_, gradReduce_;
  cl::Buffer packedForward_, packedBackward_, partial_;
};

// One separable 4D convolution's forward, fused (kernels/conv4d_fused.cl): the photometric
// convolution cin -> f followed by the spatial convolution f -> cout (+ ReLU), with the
// intermediate kept in a private ring of three spatial rows instead of memory. Runs the network's
// first pair in training and in inference on patches (UNet4d); FirstConv4dBackward is its
// backward, which needs only the pair's input.
//   x [n][bh][bw][w][w][cin] -> y [n][bh-2][bw-2][w][w][cout]; weights as the two ops take them.
struct FusedConv4dShape {
  int n = 1, bh = 5, bw = 5, w = 48, cin = 1, f = 16, cout = 16;
  bool relu = true;
  PhotometricConvShape photometric() const { return {n, bh, bw, w, cin, f}; }
  SpatialConvShape spatial() const { return {n, bh, bw, w, f, cout, relu}; }
  // The two ops' FLOP (the kernel recomputes a little of the photometric part: docs/kernels.md).
  double flops() const { return photometric().flops() + spatial().flops(); }
  // Multiply-adds x 2 of the pair as one 4D convolution with the 81 x cout combined weights
  // (cin = 1: FusedConv4d's forward; the weight correlations of FirstConv4dBackward do the same).
  double combinedFlops() const { return 2.0 * n * (bh - 2) * (bw - 2) * w * w * 81 * cout; }
  // Compulsory traffic: x, y and both weights once each (the intermediate never leaves cache).
  double bytes() const {
    return 4.0 * (photometric().inputCount() + spatial().outputCount() + photometric().weightCount() +
                  spatial().weightCount());
  }
  void validate() const;  // throws clps::Error naming the bad field
};

class FusedConv4d {
 public:
  using Shape = FusedConv4dShape;
  FusedConv4d(cl::Context& ctx, const Shape& shape);
  const Shape& shape() const { return shape_; }
  // y = [relu](spatial(photometric(x, obsWeights), spatialWeights)); enqueued without waiting,
  // any batch n from 1 up to the constructed one. With cin = 1 (the network's first pair) the two
  // convolutions run as one 4D convolution with the 81 x cout combined weights (81 multiply-adds
  // per output cell and channel where the two need 169 at f = cout = 16, b = 5); else z stays in
  // a private ring of three spatial rows.
  void forward(const cl::Buffer& x, const cl::Buffer& obsWeights, const cl::Buffer& spatialWeights, cl::Buffer& y,
               int n = kBuiltBatch);
  // Multiply-adds x 2 that forward does at the constructed batch (cin = 1: Shape::combinedFlops();
  // else Shape::flops(), the two ops').
  double flops() const;

 private:
  cl::Context& ctx_;
  Shape shape_;
  int vec_ = 16, columnsPerItem_ = 3;
  cl::Kernel packObs_, packSpatial_, combine_, fused_;
  cl::Buffer packedObs_, packedSpatial_, combined_;
};

// The backward pass of the network's first separable 4D convolution (cin = 1: its input, the
// observation maps, needs no gradient): both weight gradients from the pair's input x and dy
// alone, as contractions of the 81 x cout correlations of x with dy with the other convolution's
// weights (kernels/conv4d_fused.cl), so the intermediate z and its gradient dz are neither kept
// nor computed. Shapes as FusedConv4dShape with cin = 1. Enqueued without waiting; any batch n
// from 1 up to the constructed one; dy is the gradient w.r.t. the spatial pre-ReLU output.
class FirstConv4dBackward {
 public:
  using Shape = FusedConv4dShape;
  FirstConv4dBackward(cl::Context& ctx, const Shape& shape);
  const Shape& shape() const { return shape_; }
  // obsGradWeights [3][3][1][f], spatialGradWeights [3][3][f][cout] (overwritten).
  void backward(const cl::Buffer& x, const cl::Buffer& dy, const cl::Buffer& obsWeights,
                const cl::Buffer& spatialWeights, cl::Buffer& obsGradWeights, cl::Buffer& spatialGradWeights,
                int n = kBuiltBatch);
  // Multiply-adds x 2 that it does (the correlations; the contractions are negligible), and the
  // FLOP of the passes it replaces: the spatial weight gradient from z, the spatial backwardData
  // and the photometric weight gradient of dz.
  double flops() const { return shape_.combinedFlops(); }
  double replacedFlops() const { return shape_.spatial().flops() + shape_.flops(); }
  double bytes() const { return shape_.bytes(); }

 private:
  cl::Context& ctx_;
  Shape shape_;
  int coutVec_ = 16;
  cl::Kernel correlate_, reduce_, spatialContract_, photometricContract_;
  cl::Buffer partial_, correlations_;
};

namespace ref {
// y = [relu](conv(x, weights)) (relu as in the shape).
std::vector<double> spatialConvForward(const SpatialConvShape& s, const std::vector<double>& x,
                                       const std::vector<double>& weights);
// Gradients given dy w.r.t. the pre-ReLU output.
std::vector<double> spatialConvBackwardData(const SpatialConvShape& s, const std::vector<double>& dy,
                                            const std::vector<double>& weights);
std::vector<double> spatialConvBackwardWeights(const SpatialConvShape& s, const std::vector<double>& x,
                                               const std::vector<double>& dy);
// The fused forward: the two references one after the other.
std::vector<double> fusedConv4dForward(const FusedConv4dShape& s, const std::vector<double>& x,
                                       const std::vector<double>& obsWeights,
                                       const std::vector<double>& spatialWeights);
// The first convolution's backward by the definitions: the photometric weight gradient of the
// spatial backwardData, and the spatial weight gradient of z = photometric(x).
std::vector<double> firstConv4dPhotometricWeightGradient(const FusedConv4dShape& s, const std::vector<double>& x,
                                                         const std::vector<double>& dy,
                                                         const std::vector<double>& spatialWeights);
std::vector<double> firstConv4dSpatialWeightGradient(const FusedConv4dShape& s, const std::vector<double>& x,
                                                     const std::vector<double>& dy,
                                                     const std::vector<double>& obsWeights);
}  // namespace ref

}  // namespace clps::nn
