// Host side of kernels/winograd.cl: the tiles, vector widths and work-group of one Winograd
// convolution, its filter transform and launch (docs/winograd.md).
#include "clps/nn/winograd.hpp"

#include <algorithm>
#include <sstream>

#include "clps/nn/conv2d.hpp"
#include "nn/ops_common.hpp"

namespace clps::nn::detail {

namespace {
// The widest of 16, 8, 4, 2, 1 lanes up to `widest` that divides every count (0 divides all).
int dividingWidth(int widest, int a, int b = 0) {
  for (int v : {16, 8, 4, 2})
    if (v <= widest && a % v == 0 && b % v == 0) return v;
  return 1;
}
}  // namespace

Tolerance winogradTolerance(Tolerance direct, int tile) {
  const double growth = tile == 2 ? 3.0 * 2.0 * 1.5 : 19.0 * 10.0 * 1.0;
  return {direct.atol * growth, direct.rtol * growth};
}

Tolerance winogradWeightTolerance(Tolerance direct, int tile) {
  const double growth = tile == 2 ? 2.0 * 2.0 * 2.0 : 10.0 * 15.0 * (5.0 / 3.0);
  return {direct.atol * growth, direct.rtol * growth};
}

int winogradWeightTileFor(const cl::Context& ctx, int cin, int cout, int h, int w) {
  const auto& p = ctx.params().winograd;
  const int tile = p.backwardWeightsTile, side = std::min(h, w);
  if (tile == 0 || std::min(cin, cout) < p.minChannels || side < std::max(p.minSide, p.weightsMinSide)) return 0;
  return side >= p.f4MinSide ? tile : 2;
}

int winogradTileFor(const cl::Context& ctx, bool backwardData, int cin, int cout, int h, int w) {
  const auto& p = ctx.params().winograd;
  const int tile = backwardData ? p.backwardDataTile : p.forwardTile, side = std::min(h, w);
  if (tile == 0 || std::min(cin, cout) < p.minChannels || side < p.minSide) return 0;
  return side >= p.f4MinSide ? tile : 2;
}

WinogradConv3x3::WinogradConv3x3(cl::Context& ctx, const WinogradShape& s) : ctx_(ctx), shape_(s) {
  if (s.tile != 2 && s.tile != 4) throw Error("winograd: the output tile must be 2 or 4");
  const auto& p = ctx.params().winograd;
  const int a = s.tile + 2, positions = a * a;
  const ChannelVector v = channelVector(ctx, s.cout);
  const int ncv = s.cout > v.width ? std::max(1, p.gemmVectors) : 1;
  coutPadded_ = int(cl::roundUp(size_t(s.cout), size_t(v.width * ncv)));
  // Tiles per group: winograd.tiles_per_group, fewer where V and M would not fit the local
  // memory (winograd.local_bytes, or the device's), a multiple of the GEMM units' tiles.
  const size_t perTile = size_t(positions) * (s.cin + coutPadded_) * sizeof(float);
  const size_t padding = size_t(positions) * 2 * 16 * sizeof(float);  // the positions' padding (winograd.cl)
  const size_t budget = p.localBytes > 0 ? std::min<size_t>(p.localBytes, ctx.device().localMemBytes)
                                         : size_t(ctx.device().localMemBytes);
  const size_t tilesW = divUp(s.w, s.tile), tiles = size_t(s.maxBatch) * divUp(s.h, s.tile) * tilesW;
  size_t tb = std::min<size_t>({size_t(p.tilesPerGroup), budget > padding ? (budget - padding) / perTile : 0, tiles});
  if (tb < 1) throw Error("winograd: one tile's transforms do not fit the local memory");
  const size_t tg = std::min<size_t>(size_t(std::max(1, p.gemmTiles / ncv)), tb);  // gemm_tiles accumulators
  tilesPerGroup_ = tb / tg * tg;
  local_ = std::min<size_t>(p.local, ctx.device().maxWorkGroupSize);
  if (s.cin % s.inputPlanes != 0 || s.cout % s.outputPlanes != 0 || (s.inputPlanes > 1 && s.cinSecond > 0))
    throw Error("winograd: planes must divide their channels, and stacked planes take one input");
  const int c1 = (s.cin - s.cinSecond) / s.inputPlanes, coutPlane = s.cout / s.outputPlanes;
  std::ostringstream o;
  o << "-DWG_M=" << s.tile << " -DWG_C1=" << c1 << " -DWG_C2=" << s.cinSecond << " -DWG_COUT=" << s.cout
    << " -DWG_COUTP=" << coutPadded_ << " -DWG_IVEC=" << dividingWidth(v.width, c1, s.cinSecond)
    << " -DWG_OVEC=" << dividingWidth(v.width, coutPlane) << " -DWG_VEC=" << v.width << " -DWG_NCV=" << ncv
    << " -DWG_TB=" << tilesPerGroup_ << " -DWG_TG=" << tg << " -DWG_RELU=" << (s.relu ? 1 : 0)
    << " -DWG_XPLANES=" << s.inputPlanes << " -DWG_YPLANES=" << s.outputPlanes;
  options_ = o.str();
  filter_ = ctx.kernel("winograd", "winograd_filter_transform", options_);
  conv_ = ctx.kernel("winograd", "winograd_conv3x3", options_);
  transformed_ = cl::Buffer(ctx, size_t(positions) * s.cin * coutPadded_ * sizeof(float));
}

void WinogradConv3x3::run(const cl::Buffer& x1, const cl::Buffer& x2, const cl::Buffer& weights, cl::Buffer& y,
                          int n) {
  const WinogradShape& s = shape_;
  filter_.setArgs(weights, transformed_, s.cin, s.cout, s.flipped ? 1 : 0);
  const size_t filterItems = size_t(s.cin) * coutPadded_;
  const size_t filterLocal = convLocalSize(ctx_, filterItems);
  cl::launch(ctx_, filter_, cl::roundUp(filterItems, filterLocal), filterLocal);
  conv_.setArgs(x1, x2, transformed_, y, n, s.h, s.w);
  const size_t tiles = size_t(n) * divUp(s.h, s.tile) * divUp(s.w, s.tile);
  cl::launch(ctx_, conv_, divUp(tiles, tilesPerGroup_) * local_, local_);
}

WinogradWeightGrad::WinogradWeightGrad(cl::Context& ctx, const WinogradShape& s) : ctx_(ctx), shape_(s) {
  if (s.tile != 2 && s.tile != 4) throw Error("winograd: the output tile must be 2 or 4");
  if (s.cinSecond > 0 || s.outputPlanes != 1 || s.flipped || s.cin % s.inputPlanes != 0)
    throw Error("winograd weight gradient: one input, one output plane, forward weights");
  const auto& p = ctx.params().winograd;
  const int a = s.tile + 2, positions = a * a;
  const ChannelVector v = channelVector(ctx, s.cout);
  const int ncv = s.cout > v.width ? std::max(1, p.gemmVectors) : 1;
  const int coutPadded = int(cl::roundUp(size_t(s.cout), size_t(v.width * ncv)));
  const int cb = std::max(1, std::min(p.gradChannels, s.cin));
  const int cinPadded = int(cl::roundUp(size_t(s.cin), size_t(cb)));
  const size_t perTile = size_t(positions) * (cinPadded + coutPadded) * sizeof(float);
  const size_t padding = size_t(positions) * 2 * 16 * sizeof(float);
  const size_t budget = p.localBytes > 0 ? std::min<size_t>(p.localBytes, ctx.device().localMemBytes)
                                         : size_t(ctx.device().localMemBytes);
  const size_t tiles = size_t(s.maxBatch) * divUp(s.h, s.tile) * divUp(s.w, s.tile);
  tilesPerGroup_ = std::min<size_t>({size_t(p.gradTilesPerGroup), budget > padding ? (budget - padding) / perTile : 0, tiles});
  if (tilesPerGroup_ < 1) throw Error("winograd: one tile's transforms do not fit the local memory");
  maxSplits_ = std::max(1, p.gradSplits);
  local_ = std::min<size_t>(p.local, ctx.device().maxWorkGroupSize);
  const int c1 = s.cin / s.inputPlanes;
  std::ostringstream o;
  o << "-DWG_M=" << s.tile << " -DWG_C1=" << c1 << " -DWG_C2=0 -DWG_COUT=" << s.cout << " -DWG_COUTP=" << coutPadded
    << " -DWG_IVEC=" << dividingWidth(v.width, c1) << " -DWG_OVEC=" << dividingWidth(v.width, s.cout)
    << " -DWG_VEC=" << v.width << " -DWG_NCV=" << ncv << " -DWG_TB=" << tilesPerGroup_ << " -DWG_TG=1 -DWG_RELU=0"
    << " -DWG_XPLANES=" << s.inputPlanes << " -DWG_YPLANES=1 -DWG_CB=" << cb << " -DWG_CINP=" << cinPadded;
  options_ = o.str();
  grad_ = ctx.kernel("winograd", "winograd_weight_grad", options_);
  reduce_ = ctx.kernel("winograd", "winograd_weight_grad_reduce", options_);
  partial_ = cl::Buffer(ctx, size_t(maxSplits_) * positions * cinPadded * coutPadded * sizeof(float));
}

void WinogradWeightGrad::run(const cl::Buffer& x, const cl::Buffer& dy, cl::Buffer& dw, int n) {
  const WinogradShape& s = shape_;
  const size_t tiles = size_t(n) * divUp(s.h, s.tile) * divUp(s.w, s.tile);
  // No split empty: at most maxSplits_ of whole chunks each.
  const size_t chunks = divUp(tiles, tilesPerGroup_);
  const size_t splitChunks = divUp(chunks, size_t(maxSplits_));
  const int splitTiles = int(splitChunks * tilesPerGroup_), splits = int(divUp(tiles, size_t(splitTiles)));
  grad_.setArgs(x, dy, partial_, n, s.h, s.w, splitTiles);
  cl::launch(ctx_, grad_, size_t(splits) * local_, local_);
  reduce_.setArgs(partial_, dw, splits);
  const size_t items = size_t(s.cin) * s.cout, local = convLocalSize(ctx_, items);
  cl::launch(ctx_, reduce_, cl::roundUp(items, local), local);
}

}  // namespace clps::nn::detail
