// Host side of the fused photometric + spatial convolution forward, of the first pair's backward
// and of the combined pair at one output position (kernels/conv4d_fused.cl). Weights are packed
// with the two ops' own pack kernels, at the fused kernel's vector width.
#include <algorithm>
#include <string>

#include "clps/nn/conv4d_fused.hpp"
#include "clps/runtime/error.hpp"
#include "nn/ops_common.hpp"

namespace clps::nn {
namespace {

// Tiles and work-groups: the device table's fused entry (kernel_params.hpp). FU_R cells per
// work-item; FU_J columns (the z ring holds 3 x (FU_J + 2) x FU_R cells); conv4d_first_forward's
// output map rows per work-group share two of their three input rows.
const cl::FusedParams& tiles(const cl::Context& ctx) { return ctx.params().fused; }
// conv4d_first_forward: 81 combined taps (3 x 3 positions x 3 x 3 map taps).
constexpr size_t kCombinedTaps = 81;
// conv4d_first_grad_correlations: 81 correlations of x with dy per output position, 27
// work-items (one work-group) per position, each with three of them in registers.
constexpr size_t kCorrelations = kCombinedTaps;
constexpr size_t kCorrelationItemsPerPosition = 27;

std::string d(const char* name, int v) {
  return std::string(" -D") + name + "=" + std::to_string(v);
}

// The shape at batch n (default -1: the constructed one); n must lie in 1..the constructed batch.
FusedConv4dShape withBatch(FusedConv4dShape s, int n, const char* op) {
  s.n = detail::callBatch(n, s.n, op);
  return s;
}

}  // namespace

std::string FusedConv4dShape::describe() const {
  return "n=" + std::to_string(n) + " b=" + std::to_string(bh) + "x" + std::to_string(bw) + " w=" + std::to_string(w) + " " +
         std::to_string(cin) + "->" + std::to_string(f) + "->" + std::to_string(cout) + (relu ? " relu" : "");
}

void FusedConv4dShape::validate() const {
  photometric().validate();
  spatial().validate();
}

FusedConv4d::FusedConv4d(cl::Context& ctx, const Shape& shape) : OpOn(ctx, shape) {
  shape_.validate();
  const auto& s = shape_;
  const std::string fu = d("FU_W", s.w) + d("FU_BH", s.bh) + d("FU_BW", s.bw) + d("FU_CIN", s.cin) + d("FU_F", s.f) +
                         d("FU_COUT", s.cout) + d("FU_R", tiles(ctx).cellsPerItem) + d("FU_RELU", s.relu ? 1 : 0);
  if (s.cin == 1) {  // the pair as one 4D convolution with combined weights, vectors over cout
    vec_ = detail::conv4dVectorWidth(ctx.params().fused.maxVector, s.cout);
    combine_ = ctx.kernel("conv4d_fused", "conv4d_first_combine_weights", fu + d("FU_VEC", vec_));
    fused_ = ctx.kernel("conv4d_fused", "conv4d_first_forward", fu + d("FU_VEC", vec_));
    combined_ = cl::Buffer(ctx, kCombinedTaps * detail::paddedChannels(s.cout, vec_) * sizeof(float));
    return;
  }
  vec_ = detail::conv4dVectorWidth(ctx.params().fused.maxVector, std::max(s.f, s.cout));
  columnsPerItem_ = std::min(s.bw - 2, tiles(ctx).maxColumnsPerItem);
  packPhotometric_ = ctx.kernel("photometric_conv", "photometric_pack_forward",
                                d("PC_W", s.w) + d("PC_CIN", s.cin) + d("PC_COUT", s.f) + d("PC_VEC", vec_));
  packSpatial_ = ctx.kernel("spatial_conv", "spatial_pack_forward",
                            d("SC_W", s.w) + d("SC_CIN", s.f) + d("SC_COUT", s.cout) + d("SC_VEC", vec_));
  fused_ = ctx.kernel("conv4d_fused", "conv4d_fused_forward", fu + d("FU_VEC", vec_) + d("FU_J", columnsPerItem_));
  packedPhotometric_ = cl::Buffer(ctx, 9u * s.cin * detail::paddedChannels(s.f, vec_) * sizeof(float));
  packedSpatial_ = cl::Buffer(ctx, 9u * s.f * detail::paddedChannels(s.cout, vec_) * sizeof(float));
}

double FusedConv4d::flops() const { return shape_.cin == 1 ? shape_.combinedFlops() : shape_.flops(); }

void FusedConv4d::forward(const cl::Buffer& x, const cl::Buffer& photometricWeights, const cl::Buffer& spatialWeights,
                          cl::Buffer& y, int n) {
  const Shape s = withBatch(shape_, n, "FusedConv4d");
  n = s.n;
  detail::requireFloats(x, s.photometric().inputCount(), "FusedConv4d", "x");
  detail::requireFloats(photometricWeights, s.photometric().weightCount(), "FusedConv4d", "photometricWeights");
  detail::requireFloats(spatialWeights, s.spatial().weightCount(), "FusedConv4d", "spatialWeights");
  detail::requireFloats(y, s.spatial().outputCount(), "FusedConv4d", "y");
  const auto& t = tiles(ctx_);
  const size_t ublocks = (s.w + t.cellsPerItem - 1) / t.cellsPerItem;
  if (s.cin == 1) {
    const size_t combined = kCombinedTaps * detail::paddedChannels(s.cout, vec_);
    combine_.setArgs(photometricWeights, spatialWeights, combined_);
    detail::launchSmall(ctx_, combine_, combined);
    const size_t rows = static_cast<size_t>(n) * (s.bh - 2) * (s.bw - 2) * s.w;
    const size_t cblocks = (s.cout + vec_ - 1) / vec_;
    fused_.setArgs(x, combined_, y, n);
    cl::launch(ctx_, fused_, cl::NDRange(ublocks, cl::roundUp(rows, t.firstRowsPerGroup), cblocks),
               cl::NDRange(ublocks, t.firstRowsPerGroup, 1));
    return;
  }
  const size_t photometricPacked = 9u * s.cin * detail::paddedChannels(s.f, vec_);
  const size_t spatialPacked = 9u * s.f * detail::paddedChannels(s.cout, vec_);
  packPhotometric_.setArgs(photometricWeights, packedPhotometric_);
  detail::launchSmall(ctx_, packPhotometric_, photometricPacked);
  packSpatial_.setArgs(spatialWeights, packedSpatial_);
  detail::launchSmall(ctx_, packSpatial_, spatialPacked);
  const size_t jblocks = (s.bw - 2 + columnsPerItem_ - 1) / columnsPerItem_;
  const size_t rows = static_cast<size_t>(n) * s.w;
  fused_.setArgs(x, packedPhotometric_, packedSpatial_, y, n);
  cl::launch(ctx_, fused_, cl::NDRange(ublocks, cl::roundUp(rows, t.rowsPerGroup), jblocks),
             cl::NDRange(ublocks, t.rowsPerGroup, 1));
}

FirstConv4dBackward::FirstConv4dBackward(cl::Context& ctx, const Shape& shape) : OpOn(ctx, shape) {
  shape_.validate();
  const auto& s = shape_;
  if (s.cin != 1)
    throw clps::Error("FirstConv4dBackward: cin must be 1 (the network's input), got " + std::to_string(s.cin));
  // The correlations vectorise over cout (dy's channels).
  coutVec_ = detail::conv4dVectorWidth(ctx.params().fused.backwardMaxVector, s.cout);
  const std::string fu = d("FU_W", s.w) + d("FU_BH", s.bh) + d("FU_BW", s.bw) + d("FU_CIN", 1) + d("FU_F", s.f) +
                         d("FU_COUT", s.cout) + d("FU_VEC", coutVec_);
  correlate_ = ctx.kernel("conv4d_fused", "conv4d_first_grad_correlations", fu);
  reduce_ = ctx.kernel("conv4d_fused", "conv4d_reduce_slices", fu);
  spatialContract_ = ctx.kernel("conv4d_fused", "conv4d_first_spatial_grad_contract", fu);
  photometricContract_ = ctx.kernel("conv4d_fused", "conv4d_first_photometric_grad_contract", fu);
  // One slice of the 81 correlations per output position.
  const size_t positions = static_cast<size_t>(s.n) * (s.bh - 2) * (s.bw - 2);
  partial_ = cl::Buffer(ctx, positions * kCorrelations * detail::paddedChannels(s.cout, coutVec_) * sizeof(float));
  correlations_ = cl::Buffer(ctx, kCorrelations * s.cout * sizeof(float));
}

void FirstConv4dBackward::backward(const cl::Buffer& x, const cl::Buffer& dy, const cl::Buffer& photometricWeights,
                                   const cl::Buffer& spatialWeights, cl::Buffer& photometricGradWeights,
                                   cl::Buffer& spatialGradWeights, int n) {
  const Shape s = withBatch(shape_, n, "FirstConv4dBackward");
  n = s.n;
  const char* op = "FirstConv4dBackward";
  detail::requireFloats(x, s.photometric().inputCount(), op, "x");
  detail::requireFloats(dy, s.spatial().outputCount(), op, "dy");
  detail::requireFloats(photometricWeights, s.photometric().weightCount(), op, "photometricWeights");
  detail::requireFloats(spatialWeights, s.spatial().weightCount(), op, "spatialWeights");
  detail::requireFloats(photometricGradWeights, s.photometric().weightCount(), op, "photometricGradWeights");
  detail::requireFloats(spatialGradWeights, s.spatial().weightCount(), op, "spatialGradWeights");
  const size_t positions = static_cast<size_t>(n) * (s.bh - 2) * (s.bw - 2);
  correlate_.setArgs(x, dy, partial_, n);
  cl::launch(ctx_, correlate_, positions * kCorrelationItemsPerPosition, kCorrelationItemsPerPosition);
  const size_t correlations = kCorrelations * s.cout;
  reduce_.setArgs(partial_, correlations_, static_cast<int>(positions), static_cast<int>(kCorrelations), s.cout,
                  static_cast<int>(detail::paddedChannels(s.cout, coutVec_)));
  detail::launchSmall(ctx_, reduce_, correlations);
  spatialContract_.setArgs(correlations_, photometricWeights, spatialGradWeights);
  detail::launchSmall(ctx_, spatialContract_, s.spatial().weightCount());
  photometricContract_.setArgs(correlations_, spatialWeights, photometricGradWeights);
  detail::launchSmall(ctx_, photometricContract_, s.photometric().weightCount());
}

CombinedConv4d::CombinedConv4d(cl::Context& ctx, const Shape& shape) : OpOn(ctx, shape) {
  shape_.validate();
  const auto& s = shape_;
  if (s.bh != 3 || s.bw != 3)
    throw clps::Error("CombinedConv4d: the neighbourhood must be 3x3 (one output position), got " +
                      std::to_string(s.bh) + "x" + std::to_string(s.bw));
  conv_ = std::make_unique<PhotometricConv>(ctx, PhotometricConvShape{s.n, 1, 1, s.w, s.cin, s.cout, 9, s.relu});
  const std::string fu = d("FU_CIN", s.cin) + d("FU_F", s.f) + d("FU_COUT", s.cout);
  combine_ = ctx.kernel("conv4d_fused", "conv4d_combine_weights", fu);
  photometricContract_ = ctx.kernel("conv4d_fused", "conv4d_combined_photometric_grad_contract", fu);
  spatialContract_ = ctx.kernel("conv4d_fused", "conv4d_combined_spatial_grad_contract", fu);
  combined_ = cl::Buffer(ctx, conv_->shape().weightCount() * sizeof(float));
  combinedGrad_ = cl::Buffer(ctx, conv_->shape().weightCount() * sizeof(float));
}

void CombinedConv4d::combine(const cl::Buffer& photometricWeights, const cl::Buffer& spatialWeights) {
  detail::requireFloats(photometricWeights, shape_.photometric().weightCount(), "CombinedConv4d", "photometricWeights");
  detail::requireFloats(spatialWeights, shape_.spatial().weightCount(), "CombinedConv4d", "spatialWeights");
  combine_.setArgs(photometricWeights, spatialWeights, combined_);
  detail::launchSmall(ctx_, combine_, conv_->shape().weightCount());
}

void CombinedConv4d::forward(const cl::Buffer& x, const cl::Buffer& photometricWeights,
                             const cl::Buffer& spatialWeights, cl::Buffer& y, int n) {
  const Shape s = withBatch(shape_, n, "CombinedConv4d");
  n = s.n;
  detail::requireFloats(x, s.photometric().inputCount(), "CombinedConv4d", "x");
  detail::requireFloats(y, s.spatial().outputCount(), "CombinedConv4d", "y");
  combine(photometricWeights, spatialWeights);
  conv_->forward(x, combined_, y, n);
}

void CombinedConv4d::backward(const cl::Buffer& x, const cl::Buffer& dy, const cl::Buffer& photometricWeights,
                              const cl::Buffer& spatialWeights, cl::Buffer* dx, cl::Buffer& photometricGradWeights,
                              cl::Buffer& spatialGradWeights, int n) {
  const Shape s = withBatch(shape_, n, "CombinedConv4d");
  n = s.n;
  detail::requireFloats(x, s.photometric().inputCount(), "CombinedConv4d", "x");
  detail::requireFloats(dy, s.spatial().outputCount(), "CombinedConv4d", "dy");
  if (dx) detail::requireFloats(*dx, s.photometric().inputCount(), "CombinedConv4d", "dx");
  detail::requireFloats(photometricGradWeights, shape_.photometric().weightCount(), "CombinedConv4d",
                        "photometricGradWeights");
  detail::requireFloats(spatialGradWeights, shape_.spatial().weightCount(), "CombinedConv4d", "spatialGradWeights");
  combine(photometricWeights, spatialWeights);
  if (dx) conv_->backwardData(dy, combined_, *dx, n);
  conv_->backwardWeights(x, dy, combinedGrad_, n);
  photometricContract_.setArgs(combinedGrad_, spatialWeights, photometricGradWeights);
  detail::launchSmall(ctx_, photometricContract_, shape_.photometric().weightCount());
  spatialContract_.setArgs(combinedGrad_, photometricWeights, spatialGradWeights);
  detail::launchSmall(ctx_, spatialContract_, shape_.spatial().weightCount());
}

}  // namespace clps::nn
