// The fused forms of the network's separable 4D convolution (kernels/conv4d_fused.cl): the
// photometric then spatial convolution of one pair as one op (FusedConv4d), and the first
// pair's backward from its input alone (FirstConv4dBackward). Front4d (clps/nn/unet4d.hpp)
// decides where they run. References: src/nn/conv4d_fused_ref.cpp (the two ops' references in
// sequence, clps/nn/photometric_conv.hpp and clps/nn/spatial_conv.hpp).
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "clps/nn/op.hpp"
#include "clps/nn/op_base.hpp"
#include "clps/nn/photometric_conv.hpp"
#include "clps/nn/spatial_conv.hpp"
#include "clps/runtime/context.hpp"

namespace clps::nn {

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
  std::string describe() const;  // "n=64 b=5x5 w=48 1->16->16 relu"
  void validate() const;  // throws clps::Error naming the bad field
};

class FusedConv4d : public OpOn<FusedConv4dShape> {
 public:
  FusedConv4d(cl::Context& ctx, const Shape& shape);
  // y = [relu](spatial(photometric(x, photometricWeights), spatialWeights)); enqueued without waiting,
  // any batch n from 1 up to the constructed one. With cin = 1 (the network's first pair) the two
  // convolutions run as one 4D convolution with the 81 x cout combined weights (81 multiply-adds
  // per output cell and channel where the two need 169 at f = cout = 16, b = 5); else z stays in
  // a private ring of three spatial rows.
  void forward(const cl::Buffer& x, const cl::Buffer& photometricWeights, const cl::Buffer& spatialWeights,
               cl::Buffer& y, int n = kBuiltBatch);
  // Multiply-adds x 2 that forward does at the constructed batch (cin = 1: Shape::combinedFlops();
  // else Shape::flops(), the two ops').
  double flops() const;

 private:
  int vec_ = 16, columnsPerItem_ = 3;
  cl::Kernel packPhotometric_, packSpatial_, combine_, fused_;
  cl::Buffer packedPhotometric_, packedSpatial_, combined_;
};

// The backward pass of the network's first separable 4D convolution (cin = 1: its input, the
// observation maps, needs no gradient): both weight gradients from the pair's input x and dy
// alone, as contractions of the 81 x cout correlations of x with dy with the other convolution's
// weights (kernels/conv4d_fused.cl), so the intermediate z and its gradient dz are neither kept
// nor computed. Shapes as FusedConv4dShape with cin = 1. Enqueued without waiting; any batch n
// from 1 up to the constructed one; dy is the gradient w.r.t. the spatial pre-ReLU output.
class FirstConv4dBackward : public OpOn<FusedConv4dShape> {
 public:
  FirstConv4dBackward(cl::Context& ctx, const Shape& shape);
  // photometricGradWeights [3][3][1][f], spatialGradWeights [3][3][f][cout] (overwritten).
  void backward(const cl::Buffer& x, const cl::Buffer& dy, const cl::Buffer& photometricWeights,
                const cl::Buffer& spatialWeights, cl::Buffer& photometricGradWeights, cl::Buffer& spatialGradWeights,
                int n = kBuiltBatch);
  // Multiply-adds x 2 that it does (the correlations; the contractions are negligible), and the
  // FLOP of the passes it replaces: the spatial weight gradient from z, the spatial backwardData
  // and the photometric weight gradient of dz.
  double flops() const { return shape_.combinedFlops(); }
  double replacedFlops() const { return shape_.spatial().flops() + shape_.flops(); }
  double bytes() const { return shape_.bytes(); }

 private:
  int coutVec_ = 16;
  cl::Kernel correlate_, reduce_, spatialContract_, photometricContract_;
  cl::Buffer partial_, correlations_;
};

// A pair on a 3x3 neighbourhood (bh = bw = 3: one output position, which is the network's last
// pair in training and in inference on patches) as one 4D convolution, forward and backward:
// the 9 positions' maps are 9 x cin stacked channels of one photometric convolution
// (PhotometricConv with planes = 9) with the combined weights
// wc[t][p][ci][co] = sum_f wo[t][ci][f] ws[p][f][co] (kernels/conv4d_fused.cl). 81 cin cout
// multiply-adds per output cell where the two ops need 81 cin f + 9 f cout (0.9x at
// cin = f = cout), and z and dz are neither stored nor computed. On a tile (bh > 3) the two
// ops share each position's photometric output among 9 neighbours and need 4.5x fewer, so
// Front4d runs this only at one output position.
class CombinedConv4d : public OpOn<FusedConv4dShape> {
 public:
  CombinedConv4d(cl::Context& ctx, const Shape& shape);  // throws unless bh = bw = 3
  // y = [relu](spatial(photometric(x))); enqueued, any batch n up to the constructed one.
  void forward(const cl::Buffer& x, const cl::Buffer& photometricWeights, const cl::Buffer& spatialWeights,
               cl::Buffer& y, int n = kBuiltBatch);
  // From dy, the gradient w.r.t. the pre-ReLU output: the input gradient dx (skipped when null)
  // and both weight gradients (overwritten).
  void backward(const cl::Buffer& x, const cl::Buffer& dy, const cl::Buffer& photometricWeights,
                const cl::Buffer& spatialWeights, cl::Buffer* dx, cl::Buffer& photometricGradWeights,
                cl::Buffer& spatialGradWeights, int n = kBuiltBatch);
  // Multiply-adds x 2 of one pass (forward, backwardData and the weight gradient alike).
  double flops() const { return conv_->shape().flops(); }

 private:
  void combine(const cl::Buffer& photometricWeights, const cl::Buffer& spatialWeights);
  std::unique_ptr<PhotometricConv> conv_;  // planes = 9, cin -> cout, the pair's ReLU
  cl::Kernel combine_, photometricContract_, spatialContract_;
  cl::Buffer combined_, combinedGrad_;  // wc and dwc, [3][3][9 cin][cout]
};

namespace ref {
// The fused forward: the two references one after the other.
std::vector<double> fusedConv4dForward(const FusedConv4dShape& s, const std::vector<double>& x,
                                       const std::vector<double>& photometricWeights,
                                       const std::vector<double>& spatialWeights);
// The first convolution's backward by the definitions: the photometric weight gradient of the
// spatial backwardData, and the spatial weight gradient of z = photometric(x).
std::vector<double> firstConv4dPhotometricWeightGradient(const FusedConv4dShape& s, const std::vector<double>& x,
                                                         const std::vector<double>& dy,
                                                         const std::vector<double>& spatialWeights);
std::vector<double> firstConv4dSpatialWeightGradient(const FusedConv4dShape& s, const std::vector<double>& x,
                                                     const std::vector<double>& dy,
                                                     const std::vector<double>& photometricWeights);
}  // namespace ref

}  // namespace clps::nn
