// Transposed 2D convolution of the U-Net's decoder on the device (kernels/transposed_conv2d.cl)
// and its scalar references: 3x3, stride 2, Keras Conv2DTranspose padding='same' (output exactly
// 2H x 2W), no bias, optional fused ReLU in the forward pass.
//   Layouts: x [N][H][W][Cin], y [N][2H][2W][Cout], weights [3][3][Cin][Cout].
//   forward:          out[n][2i+ky][2j+kx][co] += in[n][i][j][ci] * w[ky][kx][ci][co]
//                     for every (i, j, ky, kx) with 2i+ky < 2H and 2j+kx < 2W (then max(., 0) when relu)
//   backwardData:     din[n][i][j][ci] = sum_{ky,kx,co, inside} dout[n][2i+ky][2j+kx][co] * w[ky][kx][ci][co]
//   backwardWeights:  dw[ky][kx][ci][co] = sum_{n,i,j, inside} in[n][i][j][ci] * dout[n][2i+ky][2j+kx][co]
// Equivalents elsewhere (derivation in kernels/transposed_conv2d.cl):
//   TensorFlow/Keras: Conv2DTranspose(kernel 3, strides 2, padding='same') with Keras' kernel
//     kk[ky][kx][co][ci] = w[ky][kx][ci][co].
//   PyTorch: ConvTranspose2d(Cin, Cout, 3, stride=2, padding=0, output_padding=0) followed by
//     cropping the (2H+1) x (2W+1) output to its first 2H rows and 2W columns, with weight
//     wt[ci][co][ky][kx] = w[ky][kx][ci][co] (axes permuted, no flip). NOT ConvTranspose2d(padding=1,
//     output_padding=1): that one crops the first row/column instead (out[2i+ky-1][2j+kx-1]).
#pragma once

#include <string>
#include <vector>

#include "clps/nn/conv2d.hpp"
#include "clps/runtime/context.hpp"

namespace clps::nn {

struct TransposedConv2dShape {
  int n = 1, h = 1, w = 1;  // batch and INPUT height/width; the output is 2h x 2w
  int cin = 1, cout = 1;    // channels, 1..256
  bool relu = false;        // forward output is max(tconv, 0)

  size_t inputCount() const { return size_t(n) * h * w * cin; }
  size_t outputCount() const { return size_t(n) * 4 * h * w * cout; }
  size_t weightCount() const { return size_t(9) * cin * cout; }
  // Nominal FLOP of one pass: 2 * N*H*W * 9 * Cin*Cout (every input pixel meets all 9 taps; the
  // few cropped at the bottom/right edge are counted too). The same for the three passes.
  double flops(ConvPass pass = ConvPass::Forward) const;
  double bytes(ConvPass pass = ConvPass::Forward) const;
  std::string describe() const;  // "n64 6x6->12x12 128->64 relu"
  void validate() const;
};

// Built once per shape (the op convention of clps/nn/op.hpp).
// The passes (ConvOp, clps/nn/op_base.hpp): y [n][2h][2w][cout] from x [n][h][w][cin] and weights
// [3][3][cin][cout]; dx [n][h][w][cin] from dy [n][2h][2w][cout]; dweights [3][3][cin][cout].
class TransposedConv2d : public ConvOp<TransposedConv2dShape> {
 public:
  TransposedConv2d(cl::Context& ctx, const Shape& shape);
  std::string options(ConvPass pass) const override;

 private:
  void run(ConvPass pass, const cl::Buffer& a, const cl::Buffer& b, cl::Buffer& out, int n) override;
  size_t forwardItems(int n) const;
  size_t backwardItems(int n) const;
  size_t forwardLocal_, backwardLocal_, transformLocal_;
  cl::Kernel forward_, backwardData_, transform_;
  std::string forwardOptions_, backwardDataOptions_;
  cl::Buffer transposedWeights_;  // [3][3][cout][cin]
  detail::ConvWeightGradient weightGradient_;
  int forwardPx_, forwardNb_, forwardTiles_, backwardPx_, backwardNb_, backwardBv_, backwardTiles_;
};

// Scalar reference of the passes (src/nn/transposed_conv2d_ref.cpp; operands: clps/nn/op.hpp).
namespace ref {
std::vector<double> conv(ConvPass pass, const TransposedConv2dShape& s, const std::vector<double>& a,
                         const std::vector<double>& b);
}  // namespace ref

}  // namespace clps::nn
