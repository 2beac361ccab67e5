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

#include <string>
#include <vector>

#include "clps/nn/op.hpp"
#include "clps/nn/op_base.hpp"
#include "clps/nn/photometric_conv.hpp"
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
  double flops(ConvPass = ConvPass::Forward) const { return 2.0 * n * oh() * ow() * cells() * 9 * cin * cout; }
  // Compulsory traffic of one pass: input, output and weights once each.
  double bytes(ConvPass = ConvPass::Forward) const { return 4.0 * (inputCount() + outputCount() + weightCount()); }
  std::string describe() const;  // "n=64 b=5x5 w=48 cin=16 cout=16 relu"
  void validate() const;  // throws clps::Error naming the bad field
};

// The passes: ConvOp (clps/nn/op_base.hpp).
class SpatialConv : public ConvOp<SpatialConvShape> {
 public:
  SpatialConv(cl::Context& ctx, const Shape& shape);

 private:
  void run(ConvPass pass, const cl::Buffer& a, const cl::Buffer& b, cl::Buffer& out, int n) override;
  int vecForward_ = 16, vecBackward_ = 16;
  int unitsPerSample_ = 1, maxSlabs_ = 1;
  cl::Kernel packForward_, convForward_, packTransposed_, convBackward_, gradPartial_, gradReduce_;
  cl::Buffer packedForward_, packedBackward_, partial_;
};

// Scalar reference of the passes, relu as in the shape (src/nn/spatial_conv_ref.cpp; operands:
// clps/nn/op.hpp).
namespace ref {
std::vector<double> conv(ConvPass pass, const SpatialConvShape& s, const std::vector<double>& a,
                         const std::vector<double>& b);
}  // namespace ref

}  // namespace clps::nn
