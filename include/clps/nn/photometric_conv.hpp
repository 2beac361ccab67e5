// Photometric convolution (layers conv{k}_obs, the first half of a separable 4D convolution): a 3x3 'same'
// convolution (zero padding) over the two observation-map axes (v, u) of a 4D tensor, with the
// weights shared over all spatial positions. No bias. Kernels: kernels/photometric_conv.cl.
//
//   x  [n][bh][bw][w][w][cin]    (docs/kernels.md: channel-last)
//   y  [n][bh][bw][w][w][cout]
//   weights [3][3][cin][cout]
// With planes = P > 1 each output map reads P stacked input maps as P x cin channels (the 3x3
// neighbourhood of a pair's single output position, CombinedConv4d in clps/nn/conv4d_fused.hpp):
//   x  [n][bh][bw][P][w][w][cin],  weights [3][3][P * cin][cout]  (channel p * cin + ci)
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "clps/nn/op.hpp"
#include "clps/nn/winograd.hpp"
#include "clps/runtime/context.hpp"

namespace clps::nn {

struct PhotometricConvShape {
  int n = 1;    // batch (the largest a PhotometricConv built for this shape accepts)
  int bh = 1;   // spatial rows
  int bw = 1;   // spatial columns
  int w = 48;   // observation-map width (maps are w x w)
  int cin = 1;  // channels per input plane
  int cout = 16;
  int planes = 1;     // input maps stacked per output map
  bool relu = false;  // forward output through ReLU (the backward passes take d loss / d pre-ReLU)

  size_t maps() const { return static_cast<size_t>(n) * bh * bw; }  // output maps
  int stackedCin() const { return planes * cin; }                   // the convolution's input channels
  size_t inputCount() const { return maps() * planes * w * w * cin; }
  size_t outputCount() const { return maps() * w * w * cout; }
  size_t weightCount() const { return 9u * stackedCin() * cout; }
  // Multiply-adds x 2 of one pass (forward, backwardData and backwardWeights all do the same
  // count; taps on the zero padding are counted).
  double flops(ConvPass = ConvPass::Forward) const { return 2.0 * maps() * w * w * 9 * stackedCin() * cout; }
  // Compulsory traffic of one pass: input, output and weights once each (same for every pass).
  double bytes(ConvPass = ConvPass::Forward) const { return 4.0 * (inputCount() + outputCount() + weightCount()); }
  std::string describe() const;  // "n=64 b=5x5 w=48 cin=1 cout=16 planes=1 relu"
  void validate() const;  // throws clps::Error naming the bad field
};

class PhotometricConv {
 public:
  using Shape = PhotometricConvShape;
  // Builds the kernels (forward, backwardData, backwardWeights) and the scratch buffers.
  PhotometricConv(cl::Context& ctx, const Shape& shape);

  const Shape& shape() const { return shape_; }

  // The passes of the op convention (clps/nn/op.hpp): enqueued, outputs overwritten, batch `n`.
  // y = conv(x, weights).
  void forward(const cl::Buffer& x, const cl::Buffer& weights, cl::Buffer& y, int n = kBuiltBatch);
  // dx = gradient w.r.t. x given dy (layout of y).
  void backwardData(const cl::Buffer& dy, const cl::Buffer& weights, cl::Buffer& dx, int n = kBuiltBatch);
  // dweights = gradient w.r.t. the weights given the forward input x and dy.
  void backwardWeights(const cl::Buffer& x, const cl::Buffer& dy, cl::Buffer& dweights, int n = kBuiltBatch);
  // The Winograd output tile of a pass (forward, backwardData: the device table's winograd.*
  // entries, as for Conv2d), 0 where it runs the direct kernel.
  int winogradTile(ConvPass pass) const;

 private:
  cl::Context& ctx_;
  Shape shape_;
  int vecForward_ = 16, vecBackward_ = 16;  // output-channel vector widths of the two convolutions
  cl::Kernel packForward_, convForward_, packTransposed_, convBackward_, gradPartial_, gradReduce_;
  cl::Buffer packedForward_, packedBackward_, partial_;
  int maxSlabs_ = 1;
  std::unique_ptr<detail::WinogradConv3x3> winogradForward_, winogradBackwardData_;  // null: direct
  std::unique_ptr<detail::WinogradWeightGrad> winogradWeights_;                      // null: direct
};

// Scalar references (double accumulation), for tests and benchmarks.
namespace ref {
std::vector<double> photometricConvForward(const PhotometricConvShape& s, const std::vector<double>& x,
                                           const std::vector<double>& weights);
std::vector<double> photometricConvBackwardData(const PhotometricConvShape& s, const std::vector<double>& dy,
                                                const std::vector<double>& weights);
std::vector<double> photometricConvBackwardWeights(const PhotometricConvShape& s, const std::vector<double>& x,
                                                   const std::vector<double>& dy);
}  // namespace ref

}  // namespace clps::nn
