// Host side of the photometric convolution (kernels/photometric_conv.cl): builds the specialised
// programs once, packs weights, launches. Layout and tiling: docs/kernels.md.
#include "clps/nn/photometric_conv.hpp"

#include <algorithm>
#include <string>

#include "clps/runtime/error.hpp"
#include "nn/ops_common.hpp"

namespace clps::nn {
namespace {

// Tile sizes: the device table's photometric entry (kernel_params.hpp; how they were chosen:
// the kernel's header comment and docs/kernels.md).
const cl::PhotometricParams& tiles(const cl::Context& ctx) { return ctx.params().photometric; }

// One of the two convolutions: cin -> cout channels in all, the input (forward) or the output
// (backwardData) in `planes` stacked planes.
struct ConvProgram {
  int cin, cout, vec, inPlanes = 1, outPlanes = 1;
  bool relu = false;
};

std::string options(const cl::Context& ctx, int w, const ConvProgram& c) {
  const auto& t = tiles(ctx);
  auto d = [](const char* name, int v) { return std::string(" -D") + name + "=" + std::to_string(v); };
  return d("PC_W", w) + d("PC_CIN", c.cin) + d("PC_COUT", c.cout) + d("PC_VEC", c.vec) + d("PC_R", t.cellsPerItem) +
         d("PC_CG", t.gradChannelGroup) + d("PC_RB", t.gradRowBlock) + d("PC_XPLANES", c.inPlanes) +
         d("PC_YPLANES", c.outPlanes) + d("PC_RELU", c.relu ? 1 : 0);
}

}  // namespace

std::string PhotometricConvShape::describe() const {
  return "n=" + std::to_string(n) + " b=" + std::to_string(bh) + "x" + std::to_string(bw) + " w=" + std::to_string(w) +
         " cin=" + std::to_string(cin) + " cout=" + std::to_string(cout) + " planes=" + std::to_string(planes) +
         (relu ? " relu" : "");
}

void PhotometricConvShape::validate() const {
  auto need = [](bool ok, const std::string& what) {
    if (!ok) throw clps::Error("PhotometricConvShape: " + what);
  };
  need(n >= 1, "n must be >= 1, got " + std::to_string(n));
  need(bh >= 1 && bw >= 1, "bh and bw must be >= 1, got " + std::to_string(bh) + "x" + std::to_string(bw));
  need(w >= 1, "w must be >= 1, got " + std::to_string(w));
  need(cin >= 1 && cout >= 1, "cin and cout must be >= 1, got " + std::to_string(cin) + ", " + std::to_string(cout));
  need(planes >= 1, "planes must be >= 1, got " + std::to_string(planes));
  need(static_cast<double>(maps()) * w * w * std::max(stackedCin(), cout) < 2147483647.0,
       "tensor too large for 32-bit row indexing");
}

PhotometricConv::PhotometricConv(cl::Context& ctx, const Shape& shape) : ctx_(ctx), shape_(shape) {
  shape_.validate();
  const int stacked = shape_.stackedCin();
  vecForward_ = detail::conv4dVectorWidth(ctx.params().photometric.maxVector, shape_.cout);
  // backwardData's vectors span one output plane's channels (a vector across two planes is stored lane by lane).
  vecBackward_ = detail::conv4dVectorWidth(ctx.params().photometric.maxVector, shape_.cin);
  const std::string fwd = options(ctx, shape_.w, {stacked, shape_.cout, vecForward_, shape_.planes, 1, shape_.relu});
  const std::string bwd = options(ctx, shape_.w, {shape_.cout, stacked, vecBackward_, 1, shape_.planes, false});
  packForward_ = ctx.kernel("photometric_conv", "photometric_pack_forward", fwd);
  convForward_ = ctx.kernel("photometric_conv", "photometric_conv", fwd);
  gradPartial_ = ctx.kernel("photometric_conv", "photometric_grad_weights_partial", fwd);
  gradReduce_ = ctx.kernel("photometric_conv", "photometric_grad_weights_reduce", fwd);
  packTransposed_ = ctx.kernel("photometric_conv", "photometric_pack_transposed", bwd);
  convBackward_ = ctx.kernel("photometric_conv", "photometric_conv", bwd);
  const size_t padForward = 9u * stacked * detail::paddedChannels(shape_.cout, vecForward_);
  packedForward_ = cl::Buffer(ctx, padForward * sizeof(float));
  packedBackward_ = cl::Buffer(ctx, 9u * shape_.cout * detail::paddedChannels(stacked, vecBackward_) * sizeof(float));
  const int rows = static_cast<int>(shape_.maps() * shape_.w);
  maxSlabs_ = std::min(tiles(ctx).maxSlabs, rows);
  partial_ = cl::Buffer(ctx, static_cast<size_t>(maxSlabs_) * padForward * sizeof(float));
  // Winograd where the device table chooses it: the maps are images of the convolution, the
  // stacked planes its input channels (forward) or output channels (backwardData).
  const int maps = static_cast<int>(shape_.maps());
  detail::WinogradShape ws{maps, shape_.w, shape_.w, stacked, 0, shape_.cout, 0, shape_.relu, false};
  ws.inputPlanes = shape_.planes;
  if ((ws.tile = detail::winogradTileFor(ctx, false, stacked, shape_.cout, shape_.w, shape_.w)) > 0)
    winogradForward_ = std::make_unique<detail::WinogradConv3x3>(ctx, ws);
  ws.cin = shape_.cout, ws.cout = stacked, ws.relu = false, ws.flipped = true;
  ws.inputPlanes = 1, ws.outputPlanes = shape_.planes;
  if ((ws.tile = detail::winogradTileFor(ctx, true, shape_.cout, stacked, shape_.w, shape_.w)) > 0)
    winogradBackwardData_ = std::make_unique<detail::WinogradConv3x3>(ctx, ws);
  ws.cin = stacked, ws.cout = shape_.cout, ws.flipped = false, ws.inputPlanes = shape_.planes, ws.outputPlanes = 1;
  if ((ws.tile = detail::winogradWeightTileFor(ctx, stacked, shape_.cout, shape_.w, shape_.w)) > 0)
    winogradWeights_ = std::make_unique<detail::WinogradWeightGrad>(ctx, ws);
}

int PhotometricConv::winogradTile(ConvPass pass) const {
  const auto* w = pass == ConvPass::Forward ? winogradForward_.get()
                  : pass == ConvPass::BackwardData ? winogradBackwardData_.get() : nullptr;
  if (pass == ConvPass::BackwardWeights) return winogradWeights_ ? winogradWeights_->tile() : 0;
  return w ? w->tile() : 0;
}

namespace {
// The 'same' convolution of `in` with packed weights: shared by forward and backwardData.
void launchConv(cl::Context& ctx, cl::Kernel& conv, const cl::Buffer& in, const cl::Buffer& packed, cl::Buffer& out,
                int w, int rows, int outChannels, int vec) {
  const auto& t = tiles(ctx);
  const size_t ublocks = (w + t.cellsPerItem - 1) / t.cellsPerItem;
  const size_t cblocks = (outChannels + vec - 1) / vec;
  conv.setArgs(in, packed, out, rows);
  cl::launch(ctx, conv, cl::NDRange(ublocks, cl::roundUp(rows, t.rowsPerGroup), cblocks),
             cl::NDRange(ublocks, t.rowsPerGroup, 1));
}
}  // namespace

void PhotometricConv::forward(const cl::Buffer& x, const cl::Buffer& weights, cl::Buffer& y, int n) {
  const Shape s = detail::passShape(shape_, n, ConvPass::Forward, x, weights, y, "PhotometricConv");
  if (winogradForward_) return winogradForward_->run(x, x, weights, y, static_cast<int>(s.maps()));
  const size_t packed = 9u * s.stackedCin() * detail::paddedChannels(s.cout, vecForward_);
  packForward_.setArgs(weights, packedForward_);
  detail::launchSmall(ctx_, packForward_, packed);
  launchConv(ctx_, convForward_, x, packedForward_, y, s.w, static_cast<int>(s.maps() * s.w), s.cout, vecForward_);
}

void PhotometricConv::backwardData(const cl::Buffer& dy, const cl::Buffer& weights, cl::Buffer& dx, int n) {
  const Shape s = detail::passShape(shape_, n, ConvPass::BackwardData, dy, weights, dx, "PhotometricConv");
  if (winogradBackwardData_) return winogradBackwardData_->run(dy, dy, weights, dx, static_cast<int>(s.maps()));
  const size_t packed = 9u * s.cout * detail::paddedChannels(s.stackedCin(), vecBackward_);
  packTransposed_.setArgs(weights, packedBackward_);
  detail::launchSmall(ctx_, packTransposed_, packed);
  launchConv(ctx_, convBackward_, dy, packedBackward_, dx, s.w, static_cast<int>(s.maps() * s.w), s.stackedCin(),
             vecBackward_);
}

void PhotometricConv::backwardWeights(const cl::Buffer& x, const cl::Buffer& dy, cl::Buffer& dweights, int n) {
  const Shape s = detail::passShape(shape_, n, ConvPass::BackwardWeights, x, dy, dweights, "PhotometricConv");
  if (winogradWeights_) return winogradWeights_->run(x, dy, dweights, static_cast<int>(s.maps()));
  const int rows = static_cast<int>(s.maps() * s.w);
  // Slabs of whole row blocks, at most maxSlabs_ of them.
  int rowsPerSlab = (rows + maxSlabs_ - 1) / maxSlabs_;
  const int rowBlock = tiles(ctx_).gradRowBlock;
  rowsPerSlab = (rowsPerSlab + rowBlock - 1) / rowBlock * rowBlock;
  const int slabs = (rows + rowsPerSlab - 1) / rowsPerSlab;
  const size_t cblocks = (s.cout + vecForward_ - 1) / vecForward_;
  gradPartial_.setArgs(x, dy, partial_, rows, rowsPerSlab, slabs);
  cl::launch(ctx_, gradPartial_, cl::NDRange(slabs, cblocks), cl::NDRange(1, 1));
  gradReduce_.setArgs(partial_, dweights, slabs);
  detail::launchSmall(ctx_, gradReduce_, s.weightCount());
}

}  // namespace clps::nn
