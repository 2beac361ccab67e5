// Host side of the spatial convolution (kernels/spatial_conv.cl): builds the specialised programs
// once, packs weights, launches. Layout and tiling: docs/kernels.md.
#include "clps/nn/spatial_conv.hpp"

#include <algorithm>
#include <string>

#include "clps/runtime/error.hpp"
#include "nn/ops_common.hpp"

namespace clps::nn {
namespace {

// Tile sizes: the device table's spatial entry (kernel_params.hpp; how they were chosen: the
// kernel's header comment and docs/kernels.md).
const cl::SpatialParams& tiles(const cl::Context& ctx) { return ctx.params().spatial; }

// A work-item's block of the output (kernel header): SC_PJ columns of one row x SC_R cells. Whole
// rows where they are narrow (every input value then feeds up to three of its columns), cells up
// to the accumulator budget (wide rows have their own columns and budget).
struct ItemTile {
  int columns, cells;
};
ItemTile itemTileFor(const cl::SpatialParams& t, int ow, size_t cells) {
  const bool whole = ow <= t.maxWholeRow;
  const int columns = whole ? ow : std::min(ow, t.columnsPerItem);
  const int r = std::min(t.maxCellsPerItem, std::max(1, (whole ? t.accumulators : t.wideRowAccumulators) / columns));
  return {columns, static_cast<int>(std::min<size_t>(r, cells))};
}

std::string kernelOptions(const cl::Context& ctx, int w, int ih, int iw, int pad, int cin, int cout, int vec,
                          bool relu) {
  const auto& t = tiles(ctx);
  auto d = [](const char* name, int v) { return std::string(" -D") + name + "=" + std::to_string(v); };
  const int ow = iw - 2 + 2 * pad;
  const ItemTile tile = itemTileFor(t, ow, static_cast<size_t>(w) * w);
  return d("SC_W", w) + d("SC_IH", ih) + d("SC_IW", iw) + d("SC_PAD", pad) + d("SC_PJ", tile.columns) +
         d("SC_CIN", cin) + d("SC_COUT", cout) + d("SC_VEC", vec) + d("SC_RELU", relu ? 1 : 0) + d("SC_R", tile.cells) +
         d("SC_GV", detail::conv4dVectorWidth(ctx.params().spatial.maxVector, cin)) + d("SC_GO", t.gradOutputGroup) +
         d("SC_CB", t.gradCellBlock);
}

}  // namespace

std::string SpatialConvShape::describe() const {
  return "n=" + std::to_string(n) + " b=" + std::to_string(bh) + "x" + std::to_string(bw) + " w=" + std::to_string(w) +
         " cin=" + std::to_string(cin) + " cout=" + std::to_string(cout) + (relu ? " relu" : "");
}

void SpatialConvShape::validate() const {
  auto need = [](bool ok, const std::string& what) {
    if (!ok) throw clps::Error("SpatialConvShape: " + what);
  };
  need(n >= 1, "n must be >= 1, got " + std::to_string(n));
  need(bh >= 3 && bw >= 3,
       "bh and bw must be >= 3 for a 3x3 'valid' convolution, got " + std::to_string(bh) + "x" + std::to_string(bw));
  need(w >= 1, "w must be >= 1, got " + std::to_string(w));
  need(cin >= 1 && cout >= 1, "cin and cout must be >= 1, got " + std::to_string(cin) + ", " + std::to_string(cout));
  need(static_cast<double>(n) * bh * bw < 2147483647.0, "tensor too large for 32-bit position indexing");
}

SpatialConv::SpatialConv(cl::Context& ctx, const Shape& shape) : ConvOp(ctx, shape) {
  shape_.validate();
  vecForward_ = detail::conv4dVectorWidth(ctx.params().spatial.maxVector, shape_.cout);
  vecBackward_ = detail::conv4dVectorWidth(ctx.params().spatial.maxVector, shape_.cin);
  const auto& s = shape_;
  const std::string fwd = kernelOptions(ctx, s.w, s.bh, s.bw, 0, s.cin, s.cout, vecForward_, s.relu);
  const std::string bwd = kernelOptions(ctx, s.w, s.oh(), s.ow(), 2, s.cout, s.cin, vecBackward_, false);
  packForward_ = ctx.kernel("spatial_conv", "spatial_pack_forward", fwd);
  convForward_ = ctx.kernel("spatial_conv", "spatial_conv", fwd);
  gradPartial_ = ctx.kernel("spatial_conv", "spatial_grad_weights_partial", fwd);
  gradReduce_ = ctx.kernel("spatial_conv", "spatial_grad_weights_reduce", fwd);
  packTransposed_ = ctx.kernel("spatial_conv", "spatial_pack_transposed", bwd);
  convBackward_ = ctx.kernel("spatial_conv", "spatial_conv", bwd);
  const size_t padForward = 9u * s.cin * detail::paddedChannels(s.cout, vecForward_);
  packedForward_ = cl::Buffer(ctx, padForward * sizeof(float));
  packedBackward_ = cl::Buffer(ctx, 9u * s.cout * detail::paddedChannels(s.cin, vecBackward_) * sizeof(float));
  const int cellBlock = tiles(ctx).gradCellBlock;
  unitsPerSample_ = static_cast<int>((s.cells() + cellBlock - 1) / cellBlock);
  maxSlabs_ = std::min(tiles(ctx).maxSlabs, s.n * unitsPerSample_);
  // The weight gradient's vectors run over input channels, as backwardData's do (vecBackward_).
  const size_t gradPartialCount = 9u * s.cout * detail::paddedChannels(s.cin, vecBackward_);
  partial_ = cl::Buffer(ctx, static_cast<size_t>(maxSlabs_) * gradPartialCount * sizeof(float));
}

namespace {
void launchConv(cl::Context& ctx, cl::Kernel& conv, const cl::Buffer& in, const cl::Buffer& packed, cl::Buffer& out,
                size_t cells, int oh, int ow, int batch, int outChannels, int vec) {
  const auto& t = tiles(ctx);
  const ItemTile tile = itemTileFor(t, ow, cells);
  const size_t cblocks = (cells + tile.cells - 1) / tile.cells;
  const size_t positions = static_cast<size_t>(oh) * ((ow + tile.columns - 1) / tile.columns);
  // Work-groups of about spatial.items_per_group items: cell blocks first (a group's inputs and
  // outputs are then contiguous runs of cells: 0.81x the time of row blocks first on the
  // fully-convolutional tiles, 0.85-0.91x on the first pair's training shapes), then positions.
  const size_t local1 = std::min(cblocks, t.itemsPerGroup);
  const size_t local0 = std::min(positions, std::max<size_t>(1, t.itemsPerGroup / local1));
  conv.setArgs(in, packed, out, batch);
  cl::launch(ctx, conv,
             cl::NDRange(cl::roundUp(positions, local0), cl::roundUp(cblocks, local1),
                         static_cast<size_t>(batch) * ((outChannels + vec - 1) / vec)),
             cl::NDRange(local0, local1, 1));
}
}  // namespace

void SpatialConv::run(ConvPass pass, const cl::Buffer& a, const cl::Buffer& b, cl::Buffer& out, int n) {
  const Shape s = detail::passShape(shape_, n, pass, a, b, out, "SpatialConv");
  switch (pass) {
    case ConvPass::Forward: {  // a = x, b = weights
      const size_t packed = 9u * s.cin * detail::paddedChannels(s.cout, vecForward_);
      packForward_.setArgs(b, packedForward_);
      detail::launchSmall(ctx_, packForward_, packed);
      launchConv(ctx_, convForward_, a, packedForward_, out, s.cells(), s.oh(), s.ow(), s.n, s.cout, vecForward_);
      return;
    }
    case ConvPass::BackwardData: {  // a = dy, b = weights
      const size_t packed = 9u * s.cout * detail::paddedChannels(s.cin, vecBackward_);
      packTransposed_.setArgs(b, packedBackward_);
      detail::launchSmall(ctx_, packTransposed_, packed);
      launchConv(ctx_, convBackward_, a, packedBackward_, out, s.cells(), s.bh, s.bw, s.n, s.cin, vecBackward_);
      return;
    }
    case ConvPass::BackwardWeights: {  // a = x, b = dy
      const int units = s.n * unitsPerSample_;
      const int unitsPerSlab = (units + maxSlabs_ - 1) / maxSlabs_;
      const int slabs = (units + unitsPerSlab - 1) / unitsPerSlab;
      const size_t inputBlocks = (s.cin + vecBackward_ - 1) / vecBackward_;  // SC_GV lanes each
      gradPartial_.setArgs(a, b, partial_, units, unitsPerSlab, slabs);
      cl::launch(ctx_, gradPartial_, cl::NDRange(slabs, inputBlocks), cl::NDRange(1, 1));
      gradReduce_.setArgs(partial_, out, slabs);
      detail::launchSmall(ctx_, gradReduce_, s.weightCount());
      return;
    }
  }
}

}  // namespace clps::nn
