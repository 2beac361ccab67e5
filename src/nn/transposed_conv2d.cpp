// Host side of kernels/transposed_conv2d.cl (forward, backwardData) and of its weight gradient,
// which runs conv2d_weight_grad of kernels/conv2d.cl with the stride-2 index map.
#include "clps/nn/transposed_conv2d.hpp"

#include <algorithm>
#include <sstream>

#include "nn/ops_common.hpp"

namespace clps::nn {

double TransposedConv2dShape::flops(ConvPass) const { return 2.0 * n * h * w * 9 * double(cin) * cout; }

double TransposedConv2dShape::bytes(ConvPass) const {
  return 4.0 * (double(inputCount()) + double(outputCount()) + double(weightCount()));
}

std::string TransposedConv2dShape::describe() const {
  std::ostringstream s;
  s << "n" << n << " " << h << "x" << w << "->" << 2 * h << "x" << 2 * w << " " << cin << "->" << cout
    << (relu ? " relu" : "");
  return s.str();
}

void TransposedConv2dShape::validate() const {
  auto fail = [&](const std::string& what) { throw Error("transposed conv2d shape " + describe() + ": " + what); };
  if (n < 1 || h < 1 || w < 1) fail("batch, height and width must be >= 1");
  if (cin < 1 || cin > 256 || cout < 1 || cout > 256) fail("channel counts must be in 1..256");
  if (inputCount() > (1u << 30) || outputCount() > (1u << 30)) fail("tensor too large for 32-bit indexing");
}

namespace {

detail::ConvWeightGradient::Map weightGradMap(const TransposedConv2dShape& s) {
  // A = input (H x W), B = dOut (2H x 2W) at (2r + ky, 2c + kx), summed over the input grid.
  return {s.h, s.w, s.cin, 2 * s.h, 2 * s.w, s.cout, s.h, s.w, 3, 0, 0, 2, 1};
}

std::string kernelOptions(const detail::ChannelVector& v, int px, int nb, bool relu, int channelsIn, int bv = 1) {
  std::ostringstream o;
  o << "-DTCONV_IN_C=" << channelsIn << " -DTCONV_VEC=" << v.width << " -DTCONV_CO_PARTIAL=" << v.partial << " -DTCONV_PX=" << px
    << " -DTCONV_NB=" << nb << " -DTCONV_RELU=" << (relu ? 1 : 0) << " -DTCONV_BV=" << bv;
  return o.str();
}

// Input columns per forward work-item: 3 when it divides W, else 4 when that does, else the most
// up to 4 (the last tile then overlaps its neighbour).
int forwardColumns(int w) {
  if (w % 3 == 0) return 3;
  if (w % 4 == 0) return 4;
  return std::min(w, 4);
}
// A pass's shape at the call's batch, its buffers checked.
TransposedConv2dShape passShape(const TransposedConv2dShape& built, ConvPass pass, const cl::Buffer& first,
                                const cl::Buffer& second, const cl::Buffer& out, int n) {
  return detail::passShape(built, n, pass, first, second, out, "transposed conv2d",
                           [&] { return "transposed conv2d " + built.describe(); });
}

}  // namespace

TransposedConv2d::TransposedConv2d(cl::Context& ctx, const Shape& shape)
    : ConvOp(ctx, (shape.validate(), shape)), weightGradient_(ctx, weightGradMap(shape), shape.n) {
  const auto fv = detail::channelVector(ctx, shape.cout);
  forwardPx_ = forwardColumns(shape.w);
  forwardTiles_ = detail::divUp(shape.cout, fv.width);
  // Images per forward work-item: as many as 2 * px * nb <= conv2d.transposed_accumulators allows
  // (the accumulators of one output row; each weight vector loaded then feeds px * nb pixels).
  forwardNb_ = std::max(1, std::min(ctx.params().conv2d.transposedAccumulators / (2 * forwardPx_), shape.n));
  forwardOptions_ = kernelOptions(fv, forwardPx_, forwardNb_, shape.relu, shape.cin);
  // backwardData: pixels two apart (one apart when W = 1); conv2d.transposed_backward_vectors
  // channel vectors per work-item where Cin holds them (each dOut value loaded then feeds that
  // many FMAs), conv2d.transposed_backward_accumulators over pixels x images x vectors.
  const auto bv = detail::channelVector(ctx, shape.cin);
  const int step = shape.w >= 2 ? 2 : 1;
  const auto& params = ctx.params().conv2d;
  backwardBv_ = (params.transposedBackwardVectors >= 2 && bv.partial == 0 && shape.cin >= 2 * bv.width) ? 2 : 1;
  const int budget = std::max(backwardBv_, params.transposedBackwardAccumulators);
  backwardPx_ = std::max(1, std::min(shape.w / step, budget / backwardBv_));
  backwardNb_ = std::max(1, std::min(budget / (backwardPx_ * backwardBv_), shape.n));
  backwardTiles_ = detail::divUp(shape.cin, backwardBv_ * bv.width);
  backwardDataOptions_ = kernelOptions(bv, backwardPx_, backwardNb_, false, shape.cout, backwardBv_);
  forward_ = ctx.kernel("transposed_conv2d", "tconv2d_forward", forwardOptions_);
  backwardData_ = ctx.kernel("transposed_conv2d", "tconv2d_backward_data", backwardDataOptions_);
  transform_ = ctx.kernel("conv2d", "conv2d_weight_transform");
  transposedWeights_ = cl::Buffer(ctx, shape.weightCount() * sizeof(float));
  forwardLocal_ = detail::convLocalSize(ctx, forwardItems(shape.n));
  backwardLocal_ = detail::convLocalSize(ctx, backwardItems(shape.n));
  transformLocal_ = detail::convLocalSize(ctx, shape.weightCount());
}

size_t TransposedConv2d::forwardItems(int n) const {
  return size_t(forwardTiles_) * detail::divUp(shape_.w, forwardPx_) * detail::divUp(n, forwardNb_) * shape_.h;
}

size_t TransposedConv2d::backwardItems(int n) const {
  const int step = shape_.w >= 2 ? 2 : 1;
  return size_t(backwardTiles_) * 2 * detail::divUp(shape_.w, step * backwardPx_) * shape_.h *
         detail::divUp(n, backwardNb_);
}

std::string TransposedConv2d::options(ConvPass pass) const {
  return pass == ConvPass::Forward        ? forwardOptions_
         : pass == ConvPass::BackwardData ? backwardDataOptions_
                                          : weightGradient_.options();
}

void TransposedConv2d::run(ConvPass pass, const cl::Buffer& a, const cl::Buffer& b, cl::Buffer& out, int n) {
  const Shape s = passShape(shape_, pass, a, b, out, n);
  n = s.n;
  switch (pass) {
    case ConvPass::Forward:  // a = x, b = weights
      forward_.setArgs(a, b, out, n, s.h, s.w, s.cin, s.cout);
      cl::launch(ctx_, forward_, cl::roundUp(forwardItems(n), forwardLocal_), forwardLocal_);
      return;
    case ConvPass::BackwardData:  // a = dy, b = weights
      transform_.setArgs(b, transposedWeights_, 9, s.cin, s.cout, 0);
      cl::launch(ctx_, transform_, cl::roundUp(s.weightCount(), transformLocal_), transformLocal_);
      backwardData_.setArgs(a, transposedWeights_, out, n, s.h, s.w, s.cin, s.cout);
      cl::launch(ctx_, backwardData_, cl::roundUp(backwardItems(n), backwardLocal_), backwardLocal_);
      return;
    case ConvPass::BackwardWeights:  // a = x, b = dy
      weightGradient_.run(a, b, out, n);
      return;
  }
}

}  // namespace clps::nn
