// Winograd F(m x m, 3 x 3) convolutions on the device (kernels/winograd.cl): the 3x3 'same'
// passes of Conv2d (forward, and backwardData on flipped channel-swapped weights) where the
// device table chooses them (winograd.* entries, clps/runtime/kernel_params.hpp; docs/winograd.md).
// Same layouts and results as the direct kernels, with the rounding error of the transforms.
#pragma once

#include <string>

#include "clps/nn/op.hpp"
#include "clps/runtime/context.hpp"

namespace clps::nn::detail {

struct WinogradShape {
  int maxBatch = 1, h = 1, w = 1;
  int cin = 1;        // input channels (of both inputs together)
  int cinSecond = 0;  // > 0: the input is two tensors, cin - cinSecond then cinSecond channels
  int cout = 1;
  int tile = 2;       // m: 2 or 4
  bool relu = false;
  // The weights given are [3][3][cout][cin] of the convolution whose backwardData this is:
  // flipped taps, channels swapped (conv2d.cl's backwardData transform).
  bool flipped = false;
  // > 1: each image's input is inputPlanes stacked maps [P][h][w][cin / P] read as cin channels
  // (PhotometricConv's planes), or its output outputPlanes maps [P][h][w][cout / P].
  int inputPlanes = 1, outputPlanes = 1;
};

class WinogradConv3x3 {
 public:
  WinogradConv3x3(cl::Context& ctx, const WinogradShape& shape);
  // y [n][h][w][cout] from x1 (and x2) and weights [3][3][cin][cout] (flipped: [3][3][cout][cin]):
  // the filter transform, then the convolution. Enqueued only.
  void run(const cl::Buffer& x1, const cl::Buffer& x2, const cl::Buffer& weights, cl::Buffer& y, int n);
  const std::string& options() const { return options_; }
  int tile() const { return shape_.tile; }
  size_t tilesPerGroup() const { return tilesPerGroup_; }

 private:
  cl::Context& ctx_;
  WinogradShape shape_;
  int coutPadded_ = 0;
  size_t tilesPerGroup_ = 0, local_ = 0;
  cl::Kernel filter_, conv_;
  cl::Buffer transformed_;  // U [P][cin][coutPadded]
  std::string options_;
};

// The weight gradient dw [3][3][cin][cout] of the convolution of `shape` (its cin, cout, tile and
// inputPlanes; one input, outputPlanes 1, not flipped) from x and dy by Winograd: per tile the
// input transform V = B^T d B and dy's Z = A dy A^T, dU[p] = sum_t V[p][t]^T Z[p][t] accumulated
// per split of the tiles, then dw = G^T (sum of the splits) G. Overwrites dw; enqueued only.
class WinogradWeightGrad {
 public:
  WinogradWeightGrad(cl::Context& ctx, const WinogradShape& shape);
  void run(const cl::Buffer& x, const cl::Buffer& dy, cl::Buffer& dw, int n);
  const std::string& options() const { return options_; }
  int tile() const { return shape_.tile; }

 private:
  cl::Context& ctx_;
  WinogradShape shape_;
  size_t tilesPerGroup_ = 0, local_ = 0;
  int maxSplits_ = 1;
  cl::Kernel grad_, reduce_;
  cl::Buffer partial_;  // [split][P][cin padded][cout padded]
  std::string options_;
};

// The tolerance of a Winograd pass: the direct kernels' `direct` times the growth of rounding
// error through F(m x m, 3 x 3)'s transforms, sqrt of (||A^T|| ||B^T|| ||G||)^2 (infinity norms):
// 9 for m = 2 (3, 2, 1.5), 190 for m = 4 (19, 10, 1). The squared product bounds the error of one
// output against the direct sum's bound (every rounding aligned; Lavin & Gray 2016, Barabasz et
// al. 2020); errors of independent signs grow as its square root (docs/winograd.md, measured).
Tolerance winogradTolerance(Tolerance direct, int tile);
// The weight gradient's: the direct kernels' times ||B^T|| ||A|| ||G^T|| (infinity norms; the
// chain V, Z, G^T . G): 8 for m = 2 (2, 2, 2), 250 for m = 4 (10, 15, 5/3).
Tolerance winogradWeightTolerance(Tolerance direct, int tile);

// The output tile (0: the direct kernel) that the device table gives a 3x3 'same' convolution
// pass of these channel counts on h x w maps (winograd.* entries).
int winogradTileFor(const cl::Context& ctx, bool backwardData, int cin, int cout, int h, int w);
// The same for the weight gradient (winograd.backward_weights_tile).
int winogradWeightTileFor(const cl::Context& ctx, int cin, int cout, int h, int w);

}  // namespace clps::nn::detail
