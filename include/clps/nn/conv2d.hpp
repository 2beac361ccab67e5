// 2D convolution of the U-Net on the device (kernels/conv2d.cl) and its scalar references.
//   3x3 'same' (zero padding 1) or 1x1, stride 1, no bias, optional fused ReLU in the forward pass.
//   Layouts (docs/kernels.md): activations [N][H][W][C], weights [K][K][Cin][Cout], float32.
//   forward:          y[n][y][x][co]  = sum_{ky,kx,ci} x[n][y+ky-P][x+kx-P][ci] * w[ky][kx][ci][co]  (P = K/2)
//                     (then max(., 0) when shape.relu)
//   backwardData:     dx[n][y][x][ci] = sum_{ky,kx,co} dy[n][y-ky+P][x-kx+P][co] * w[ky][kx][ci][co]
//   backwardWeights:  dw[ky][kx][ci][co] = sum_{n,y,x} x[n][y+ky-P][x+kx-P][ci] * dy[n][y][x][co]
//   dy is the gradient w.r.t. the convolution's pre-ReLU output (the model applies ReLU's backward
//   separately). Backward passes overwrite their outputs.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "clps/nn/op.hpp"
#include "clps/nn/winograd.hpp"
#include "clps/runtime/context.hpp"

namespace clps::nn {

struct Conv2dShape {
  int n = 1, h = 1, w = 1;    // batch, image height, image width
  int cin = 1, cout = 1;      // channels, 1..256 (any count; the U-Net uses 16..256 and 16 -> 1)
  int kernel = 3;             // 3 ('same') or 1
  bool relu = false;          // forward output is max(conv, 0)
  // > 0: the forward pass takes its input as two tensors, the first firstInputChannels channels
  // and the other cin - firstInputChannels, whose channel concatenation is never stored (the
  // U-Net decoder's joins in inference). 3x3 only; no backward passes.
  int firstInputChannels = 0;

  size_t inputCount() const { return size_t(n) * h * w * cin; }
  size_t outputCount() const { return size_t(n) * h * w * cout; }
  size_t weightCount() const { return size_t(kernel) * kernel * cin * cout; }
  // Nominal FLOP of one pass: 2 * N*H*W * K*K * Cin*Cout (zero-padding taps counted, as is usual;
  // the same for the three passes).
  double flops(ConvPass pass = ConvPass::Forward) const;
  // Compulsory traffic of one pass: its two inputs read once and its output written once.
  double bytes(ConvPass pass = ConvPass::Forward) const;
  std::string describe() const;  // "n64 48x48 16->16 k3 relu" ("32+32->32": two inputs)
  void validate() const;         // throws clps::Error naming what is wrong
};

namespace detail {
// Tile choice shared by the conv2d and transposed_conv2d launchers: the vector width over an
// output-channel count, and whether its lanes must be masked (count < width).
struct ChannelVector {
  int width;    // 4, 8 or 16
  int partial;  // 0, or the number of valid lanes (count < width)
};
ChannelVector channelVector(const cl::Context& ctx, int channels);
// Register blocking of conv2d_forward: `px` pixels `step` apart x `nb` images x one channel
// vector per work-item (src/nn/conv2d.cpp chooses it).
struct ConvForwardTiling {
  ChannelVector vec;
  int px, step, nb;
};
// Local size of a 1-D launch of `items` work-items (PoCL runs a work-group's items as a loop on
// one core). Chosen once per object from its largest batch: PoCL compiles per local size.
size_t convLocalSize(const cl::Context& ctx, size_t items);

// The weight gradient as a split reduction over pixels (kernels/conv2d.cl, conv2d_weight_grad +
// conv2d_reduce_splits; index map documented there), shared by Conv2d and TransposedConv2d.
class ConvWeightGradient {
 public:
  struct Map {
    int ha, wa, cin;      // A = the forward input [n][ha][wa][cin]
    int hb, wb, cout;     // B = the output gradient [n][hb][wb][cout]
    int r, c;             // summation grid per image
    int k;                // kernel size
    int aTap, aPad, bStride, bTap;
  };
  ConvWeightGradient(cl::Context& ctx, const Map& map, int maxBatch);
  void run(const cl::Buffer& a, const cl::Buffer& b, cl::Buffer& gradWeights, int n);
  const std::string& options() const { return options_; }
  int splitsFor(int n) const;

 private:
  size_t itemsPerSplit() const;  // work-items per chunk of the reduction
  cl::Context& ctx_;
  Map map_;
  int coTiles_, ciBlocks_, maxSplits_;  // channel tiles of the kernel variant chosen
  int tapsPerItem_ = 1;                 // 3: conv2d_weight_grad_row (a tap row per work-item)
  size_t local_;
  cl::Kernel grad_, reduce_;
  cl::Buffer partials_;  // [maxSplits][k][k][cin][cout], only when maxSplits > 1
  std::string options_;
};
}  // namespace detail

// A convolution of one shape, built once (the op convention of clps/nn/op.hpp); its scratch
// buffers hold the transformed weights of backwardData and the partial sums of backwardWeights.
// A 3x3 forward or backwardData pass runs Winograd's F(m x m, 3 x 3) (clps/nn/winograd.hpp) where
// the device table's winograd.* entries choose it, else the direct kernel.
class Conv2d {
 public:
  using Shape = Conv2dShape;
  Conv2d(cl::Context& ctx, const Shape& shape);

  const Shape& shape() const { return shape_; }

  // y [n][h][w][cout] = [relu](conv(x [n][h][w][cin], weights [k][k][cin][cout]))
  void forward(const cl::Buffer& x, const cl::Buffer& weights, cl::Buffer& y, int n = kBuiltBatch);
  // The same with the input in two parts (shape.firstInputChannels > 0): y = [relu](conv(x1 ++ x2)),
  // x1 [n][h][w][firstInputChannels], x2 [n][h][w][cin - firstInputChannels].
  void forward(const cl::Buffer& x1, const cl::Buffer& x2, const cl::Buffer& weights, cl::Buffer& y, int n = kBuiltBatch);
  // dx [n][h][w][cin] from dy [n][h][w][cout]
  void backwardData(const cl::Buffer& dy, const cl::Buffer& weights, cl::Buffer& dx, int n = kBuiltBatch);
  // dweights [k][k][cin][cout] from x and dy
  void backwardWeights(const cl::Buffer& x, const cl::Buffer& dy, cl::Buffer& dweights, int n = kBuiltBatch);

  // The -D options each kernel was built with (for benchmark records and docs).
  const std::string& forwardOptions() const { return forwardOptions_; }
  const std::string& backwardDataOptions() const { return backwardDataOptions_; }
  const std::string& backwardWeightsOptions() const {
    return winogradWeights_ ? winogradWeights_->options() : weightGradient_.options();
  }
  // The Winograd output tile m of a pass, 0 where it runs the direct kernel.
  int winogradTile(ConvPass pass) const;

 private:
  cl::Context& ctx_;
  Shape shape_;
  size_t forwardLocal_, backwardLocal_, transformLocal_;
  cl::Kernel forward_, backwardData_, transform_;
  std::string forwardOptions_, backwardDataOptions_;
  cl::Buffer transposedWeights_;  // [k][k][cout][cin], flipped
  detail::ConvWeightGradient weightGradient_;
  detail::ConvForwardTiling forwardTiling_, backwardTiling_;
  std::unique_ptr<detail::WinogradConv3x3> winogradForward_, winogradBackwardData_;  // null: direct
  std::unique_ptr<detail::WinogradWeightGrad> winogradWeights_;                      // null: direct
};

// Scalar references, double accumulation (src/nn/conv2d_ref.cpp). Sizes as in the shape.
namespace ref {
std::vector<double> conv2dForward(const Conv2dShape& s, const std::vector<double>& x,
                                  const std::vector<double>& weights);
std::vector<double> conv2dBackwardData(const Conv2dShape& s, const std::vector<double>& dy,
                                       const std::vector<double>& weights);
std::vector<double> conv2dBackwardWeights(const Conv2dShape& s, const std::vector<double>& x,
                                          const std::vector<double>& dy);
}  // namespace ref

}  // namespace clps::nn
