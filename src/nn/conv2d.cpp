// Host side of kernels/conv2d.cl: tile choice, kernel construction and launches of Conv2d, and
// the split weight-gradient reduction shared with TransposedConv2d.
#include "clps/nn/conv2d.hpp"

#include <algorithm>
#include <cstdlib>
#include <sstream>

#include "nn/ops_common.hpp"

namespace clps::nn {

const char* convPassName(ConvPass pass) {
  switch (pass) {
    case ConvPass::Forward: return "forward";
    case ConvPass::BackwardData: return "backward_data";
    case ConvPass::BackwardWeights: return "backward_weights";
  }
  return "?";
}

double Conv2dShape::flops(ConvPass) const {
  return 2.0 * n * h * w * kernel * kernel * double(cin) * cout;
}

double Conv2dShape::bytes(ConvPass pass) const {
  const double in = double(inputCount()), out = double(outputCount()), wt = double(weightCount());
  switch (pass) {
    case ConvPass::Forward: return 4.0 * (in + wt + out);
    case ConvPass::BackwardData: return 4.0 * (out + wt + in);
    case ConvPass::BackwardWeights: return 4.0 * (in + out + wt);
  }
  return 0;
}

std::string Conv2dShape::describe() const {
  std::ostringstream s;
  s << "n" << n << " " << h << "x" << w << " ";
  if (firstInputChannels > 0) s << firstInputChannels << "+" << cin - firstInputChannels;
  else s << cin;
  s << "->" << cout << " k" << kernel << (relu ? " relu" : "");
  return s.str();
}

void Conv2dShape::validate() const {
  auto fail = [&](const std::string& what) { throw Error("conv2d shape " + describe() + ": " + what); };
  if (n < 1 || h < 1 || w < 1) fail("batch, height and width must be >= 1");
  if (cin < 1 || cin > 256 || cout < 1 || cout > 256) fail("channel counts must be in 1..256");
  if (kernel != 1 && kernel != 3) fail("kernel size must be 1 or 3");
  if (inputCount() > (1u << 30) || outputCount() > (1u << 30)) fail("tensor too large for 32-bit indexing");
  if (firstInputChannels < 0 || firstInputChannels >= cin) fail("the first input's channels must be in 0..cin-1");
  if (firstInputChannels > 0 && kernel != 3) fail("two inputs need a 3x3 kernel");
}

namespace detail {

// The widest vector of the device table's conv2d.max_vector that the channels fill (on CPUs the
// native width: 16-lane vectors on AVX2 take two registers each and the accumulator tiles spill,
// 1.20x over the U-Net's 78 3x3 passes on a Zen 3, docs/measurements/2026-12-17-amd-epyc.md).
ChannelVector channelVector(const cl::Context& ctx, int channels) {
  const int widest = ctx.params().conv2d.maxVector;
  int width = 4;
  if (widest >= 16 && channels >= 16) width = 16;
  else if (widest >= 8 && channels >= 8) width = 8;
  return {width, channels < width ? channels : 0};
}

size_t convLocalSize(const cl::Context& ctx, size_t items) {
  // conv2d.min_groups > 0 (PoCL): groups as large as possible while leaving that many of them to
  // balance the cores.
  const auto& p = ctx.params().conv2d;
  size_t local = p.local;
  while (p.minGroups > 0 && local > 1 && items / local < p.minGroups) local /= 2;
  return local;
}

size_t ConvWeightGradient::itemsPerSplit() const {
  return size_t(map_.k) * map_.k / tapsPerItem_ * ciBlocks_ * coTiles_;
}

int ConvWeightGradient::splitsFor(int n) const {
  // Enough work-items for every core to take many work-groups...
  const auto& p = ctx_.params().conv2d;
  const int base = static_cast<int>(itemsPerSplit());
  const int forItems = detail::divUp(static_cast<int>(p.gradMinItems), base);
  // ...and chunks small enough to stay in a core's L2 cache while all taps and channel blocks of
  // the chunk (consecutive work-items) read it: about conv2d.grad_chunk_bytes of A and B rows.
  const double rowBytes = 4.0 * (double(map_.wa) * map_.cin + double(map_.bStride) * map_.wb * map_.cout);
  const int rowsPerChunk = std::max(1, int(double(p.gradChunkBytes) / rowBytes));
  const int forCache = detail::divUp(n * map_.r, rowsPerChunk);
  return std::max(1, std::min({std::max(forItems, forCache), maxSplits_, n * map_.r}));
}

ConvWeightGradient::ConvWeightGradient(cl::Context& ctx, const Map& map, int maxBatch)
    : ctx_(ctx), map_(map) {
  // Per work-item a tile of channels with as few loads per FMA as the shape allows
  // (kernels/conv2d.cl): 8 input channels x two output-channel vectors where Cout holds two
  // vectors (0.63); else, for 3x3 maps, a whole tap row with the operand that does not move along
  // it broadcast (conv2d_weight_grad_row, 0.46; on the 32 -> 16 convolution it measured equal to
  // the axes-swapped one-tap kernel it replaced, on 16 -> 16 and the transposed 32 -> 16 1.1-1.2x
  // faster than the 16 x 1 tile); else min(Cin, 16) input channels x one output vector.
  const ChannelVector v = channelVector(ctx, map.cout), vin = channelVector(ctx, map.cin);
  std::ostringstream o;
  const char* kernelName = "conv2d_weight_grad";
  const bool rowShared = map.k == 3 && (map.aTap == 0 || map.bTap == 0);  // one operand fixed along a tap row
  const bool rowSharedA = rowShared && map.aTap == 0;                     // the transposed convolution's map
  const ChannelVector rowVec = rowSharedA ? v : vin;  // the row kernel's vectors: the moving operand
  const int rowVecCount = rowSharedA ? map.cout : map.cin, rowBcCount = rowSharedA ? map.cin : map.cout;
  if (v.partial == 0 && map.cout >= 2 * v.width && map.cin >= 8) {
    ciBlocks_ = detail::divUp(map.cin, 8);
    coTiles_ = detail::divUp(map.cout, 2 * v.width);
    o << "-DCONV_VEC=" << v.width << " -DCONV_CO_PARTIAL=0 -DCONV_CI_BLK=8 -DCONV_GRAD_COV=2";
  } else if (rowShared && rowVec.partial == 0 && rowVecCount >= rowVec.width && rowBcCount >= 8) {
    kernelName = "conv2d_weight_grad_row";
    tapsPerItem_ = 3;
    // Items per tap row: broadcast blocks (ciBlocks_) x vector tiles (coTiles_).
    ciBlocks_ = detail::divUp(rowBcCount, 8);
    coTiles_ = detail::divUp(rowVecCount, rowVec.width);
    o << "-DCONV_VEC=" << rowVec.width << " -DCONV_CO_PARTIAL=0 -DCONV_ROW_SHARED_A=" << (rowSharedA ? 1 : 0)
      << " -DCONV_ROW_BC=8";
  } else {
    const int ciBlock = std::min(map.cin, 16);
    ciBlocks_ = detail::divUp(map.cin, ciBlock);
    coTiles_ = detail::divUp(map.cout, v.width);
    o << "-DCONV_VEC=" << v.width << " -DCONV_CO_PARTIAL=" << v.partial << " -DCONV_CI_BLK=" << ciBlock
      << " -DCONV_GRAD_COV=1";
  }
  // At most conv2d.grad_max_splits chunks and conv2d.grad_partials_bytes of partial sums.
  const auto& p = ctx.params().conv2d;
  const size_t weights = size_t(map.k) * map.k * map.cin * map.cout;
  maxSplits_ = int(std::max<size_t>(1, std::min<size_t>(p.gradMaxSplits, p.gradPartialsBytes / (weights * sizeof(float)))));
  options_ = o.str();
  grad_ = ctx.kernel("conv2d", kernelName, options_);
  reduce_ = ctx.kernel("conv2d", "conv2d_reduce_splits");
  maxSplits_ = splitsFor(maxBatch);  // the most any batch up to maxBatch uses
  local_ = convLocalSize(ctx, size_t(maxSplits_) * itemsPerSplit());
  if (maxSplits_ > 1)
    partials_ = cl::Buffer(ctx, size_t(maxSplits_) * map.k * map.k * map.cin * map.cout * sizeof(float));
}

void ConvWeightGradient::run(const cl::Buffer& a, const cl::Buffer& b, cl::Buffer& gradWeights, int n) {
  const int splits = splitsFor(n);
  cl::Buffer& target = splits > 1 ? partials_ : gradWeights;
  grad_.setArgs(a, b, target, n, map_.ha, map_.wa, map_.cin, map_.hb, map_.wb, map_.cout, map_.r, map_.c, map_.k,
                map_.aTap, map_.aPad, map_.bStride, map_.bTap, splits);
  const size_t items = size_t(splits) * itemsPerSplit();
  cl::launch(ctx_, grad_, cl::roundUp(items, local_), local_);
  if (splits > 1) {
    const int count = map_.k * map_.k * map_.cin * map_.cout;
    reduce_.setArgs(partials_, gradWeights, count, splits);
    const size_t groups16 = detail::divUp(size_t(count), 16);
    const size_t local = convLocalSize(ctx_, groups16);
    cl::launch(ctx_, reduce_, cl::roundUp(groups16, local), local);
  }
}

}  // namespace detail

namespace {

using detail::ConvForwardTiling;

// About conv2d.accumulators vector accumulators per work-item: CONV_PX pixels of a row, CONV_STEP
// apart, times CONV_NB images (at most conv2d.max_images: each holds a row pointer, and 16 spilled
// them on a 4 x 4 bottleneck, a fifth of the FMA rate of the 8 x 8 layers). Chosen in order:
//  1. the least work: pixels computed per row x (1 + 1 / accumulators), within each step's
//     accumulator budget (conv2d.accumulators, conv2d.step3_accumulators). A row's last tile,
//     shifted back to end at its last pixel, recomputes pixels of the tile before it (10 pixels
//     3 apart on rows of 32 computed 60), and an item's 3 weight loads per input channel and
//     kernel row are spread over its accumulators;
//  2. CONV_STEP = 3, disjoint input windows (kernels/conv2d.cl);
//  3. with CONV_STEP = 3 the most images, with CONV_STEP = 1 the longest run of pixels, whose
//     neighbours share input values (both measured on the U-Net's layers at w = 48 and 32 on a
//     Zen 3, docs/measurements/2026-12-18-amd-epyc-issue23.md);
//  4. rule 1 compares the steps; within CONV_STEP = 1 the tile is the one with the fewest loads
//     per pixel computed: a run of px pixels loads px + 2 inputs per image, kernel row and input
//     channel, beside its 3 weights, so 12 pixels of one image beat 4 pixels of 4 images on a
//     12-wide row (1.7x the FMA rate there; docs/measurements/2026-12-23-amd-epyc-issue23.md).
ConvForwardTiling forwardTiling(const cl::Context& ctx, const Conv2dShape& s, int channelsOut) {
  const auto& p = ctx.params().conv2d;
  ConvForwardTiling best;
  best.vec = detail::channelVector(ctx, channelsOut);
  double bestWork = 0;
  for (int step : {3, 1}) {
    if (step == 3 && !(s.kernel == 3 && s.w >= 3)) continue;
    const int budget = step == 3 ? p.step3Accumulators : p.accumulators;
    const int maxPx = std::min(s.w / step, budget);
    ConvForwardTiling pick = best;  // this step's tile (rule 4), then the steps by rules 1 and 2
    double pickWork = 0, pickCost = 0;
    for (int i = 0; i < maxPx; ++i) {
      const int px = step == 3 ? i + 1 : maxPx - i;  // rule 3: the order of equal candidates
      const int span = step * px, nb = std::max(1, std::min({budget / px, s.n, p.maxImages}));
      const double computed = double(detail::divUp(s.w, span)) * span;
      const double work = computed * (1.0 + 1.0 / (px * nb));
      const double cost = step == 1 ? computed * (nb * (px + 2.0) + 3.0) / (px * nb) : work;
      if (pickCost == 0 || cost < pickCost * (1 - 1e-9)) {
        pickCost = cost, pickWork = work;
        pick.step = step, pick.px = px, pick.nb = nb;
      }
    }
    if (pickWork > 0 && (bestWork == 0 || pickWork < bestWork * (1 - 1e-9))) {
      bestWork = pickWork;
      best = pick;
    }
  }
  return best;
}

std::string kernelOptions(const ConvForwardTiling& t, int kernel, bool relu, int channelsIn, int secondChannels = 0) {
  std::ostringstream o;
  if (secondChannels > 0) o << "-DCONV_CIN_SECOND=" << secondChannels << " ";
  o << "-DCONV_CIN=" << channelsIn << " -DCONV_KSIZE=" << kernel << " -DCONV_VEC=" << t.vec.width << " -DCONV_CO_PARTIAL=" << t.vec.partial
    << " -DCONV_PX=" << t.px << " -DCONV_STEP=" << t.step << " -DCONV_NB=" << t.nb
    << " -DCONV_RELU=" << (relu ? 1 : 0);
  return o.str();
}

size_t forwardItems(const ConvForwardTiling& t, int channelsOut, int n, int h, int w) {
  return size_t(detail::divUp(channelsOut, t.vec.width)) * t.step * detail::divUp(w, t.step * t.px) * h *
         detail::divUp(n, t.nb);
}

detail::ConvWeightGradient::Map weightGradMap(const Conv2dShape& s) {
  return {s.h, s.w, s.cin, s.h, s.w, s.cout, s.h, s.w, s.kernel, 1, s.kernel / 2, 1, 0};
}

}  // namespace

Conv2d::Conv2d(cl::Context& ctx, const Shape& shape)
    : ctx_(ctx),
      shape_((shape.validate(), shape)),
      weightGradient_(ctx, weightGradMap(shape), shape.n) {
  forwardTiling_ = forwardTiling(ctx, shape, shape.cout);
  backwardTiling_ = forwardTiling(ctx, shape, shape.cin);
  const auto& fwd = forwardTiling_;
  const auto& bwd = backwardTiling_;
  forwardOptions_ = shape.firstInputChannels > 0 ? kernelOptions(fwd, shape.kernel, shape.relu, shape.firstInputChannels,
                                                                  shape.cin - shape.firstInputChannels)
                                                  : kernelOptions(fwd, shape.kernel, shape.relu, shape.cin);
  backwardDataOptions_ = kernelOptions(bwd, shape.kernel, false, shape.cout);
  forward_ = ctx.kernel("conv2d", "conv2d_forward", forwardOptions_);
  backwardData_ = ctx.kernel("conv2d", "conv2d_forward", backwardDataOptions_);
  transform_ = ctx.kernel("conv2d", "conv2d_weight_transform");
  transposedWeights_ = cl::Buffer(ctx, shape.weightCount() * sizeof(float));
  forwardLocal_ = detail::convLocalSize(ctx, forwardItems(fwd, shape.cout, shape.n, shape.h, shape.w));
  backwardLocal_ = detail::convLocalSize(ctx, forwardItems(bwd, shape.cin, shape.n, shape.h, shape.w));
  transformLocal_ = detail::convLocalSize(ctx, shape.weightCount());
  if (shape.kernel == 3) {
    detail::WinogradShape ws{shape.n, shape.h, shape.w, shape.cin, 0, shape.cout, 0, shape.relu, false};
    if ((ws.tile = detail::winogradTileFor(ctx, false, shape.cin, shape.cout, shape.h, shape.w)) > 0) {
      if (shape.firstInputChannels > 0) ws.cinSecond = shape.cin - shape.firstInputChannels;
      winogradForward_ = std::make_unique<detail::WinogradConv3x3>(ctx, ws);
      forwardOptions_ = winogradForward_->options();
    }
    if (shape.firstInputChannels == 0 && (ws.tile = detail::winogradTileFor(ctx, true, shape.cout, shape.cin, shape.h, shape.w)) > 0) {
      ws.cin = shape.cout, ws.cout = shape.cin, ws.relu = false, ws.flipped = true;
      winogradBackwardData_ = std::make_unique<detail::WinogradConv3x3>(ctx, ws);
      backwardDataOptions_ = winogradBackwardData_->options();
    }
    if (shape.firstInputChannels == 0 &&
        (ws.tile = detail::winogradWeightTileFor(ctx, shape.cin, shape.cout, shape.h, shape.w)) > 0) {
      ws.cin = shape.cin, ws.cout = shape.cout, ws.relu = false, ws.flipped = false;
      winogradWeights_ = std::make_unique<detail::WinogradWeightGrad>(ctx, ws);
    }
  }
}

int Conv2d::winogradTile(ConvPass pass) const {
  const auto* w = pass == ConvPass::Forward ? winogradForward_.get()
                  : pass == ConvPass::BackwardData ? winogradBackwardData_.get() : nullptr;
  if (pass == ConvPass::BackwardWeights) return winogradWeights_ ? winogradWeights_->tile() : 0;
  return w ? w->tile() : 0;
}

void Conv2d::forward(const cl::Buffer& x, const cl::Buffer& weights, cl::Buffer& y, int n) {
  if (shape_.firstInputChannels > 0) throw Error("conv2d " + shape_.describe() + ": forward takes two inputs");
  Shape s = shape_;
  s.n = n = detail::callBatch(n, shape_.n, [&] { return "conv2d " + shape_.describe(); });
  detail::requirePassBuffers(ConvPass::Forward, s, x, weights, y, "conv2d");
  if (winogradForward_) return winogradForward_->run(x, x, weights, y, n);
  forward_.setArgs(x, x, weights, y, n, s.h, s.w, s.cin, s.cout);  // the kernel reads no second input
  const size_t items = forwardItems(forwardTiling_, s.cout, n, s.h, s.w);
  cl::launch(ctx_, forward_, cl::roundUp(items, forwardLocal_), forwardLocal_);
}

void Conv2d::forward(const cl::Buffer& x1, const cl::Buffer& x2, const cl::Buffer& weights, cl::Buffer& y, int n) {
  if (shape_.firstInputChannels == 0) throw Error("conv2d " + shape_.describe() + ": forward takes one input");
  Shape s = shape_;
  s.n = n = detail::callBatch(n, shape_.n, [&] { return "conv2d " + shape_.describe(); });
  const std::string what = "conv2d " + s.describe() + " forward";
  const size_t pixels = size_t(n) * s.h * s.w;
  detail::requireBytes(x1, pixels * s.firstInputChannels * sizeof(float), what, "x1");
  detail::requireBytes(x2, pixels * (s.cin - s.firstInputChannels) * sizeof(float), what, "x2");
  detail::requireBytes(weights, s.weightCount() * sizeof(float), what, "weights");
  detail::requireBytes(y, s.outputCount() * sizeof(float), what, "y");
  if (winogradForward_) return winogradForward_->run(x1, x2, weights, y, n);
  forward_.setArgs(x1, x2, weights, y, n, s.h, s.w, s.firstInputChannels, s.cout);
  const size_t items = forwardItems(forwardTiling_, s.cout, n, s.h, s.w);
  cl::launch(ctx_, forward_, cl::roundUp(items, forwardLocal_), forwardLocal_);
}

void Conv2d::backwardData(const cl::Buffer& dy, const cl::Buffer& weights, cl::Buffer& dx, int n) {
  if (shape_.firstInputChannels > 0) throw Error("conv2d " + shape_.describe() + ": a two-input convolution has no backward pass");
  Shape s = shape_;
  s.n = n = detail::callBatch(n, shape_.n, [&] { return "conv2d " + shape_.describe(); });
  detail::requirePassBuffers(ConvPass::BackwardData, s, dy, weights, dx, "conv2d");
  if (winogradBackwardData_) return winogradBackwardData_->run(dy, dy, weights, dx, n);
  const int taps = s.kernel * s.kernel;
  transform_.setArgs(weights, transposedWeights_, taps, s.cin, s.cout, 1);
  cl::launch(ctx_, transform_, cl::roundUp(s.weightCount(), transformLocal_), transformLocal_);
  // The forward kernel with the roles of the channel counts swapped.
  backwardData_.setArgs(dy, dy, transposedWeights_, dx, n, s.h, s.w, s.cout, s.cin);
  const size_t items = forwardItems(backwardTiling_, s.cin, n, s.h, s.w);
  cl::launch(ctx_, backwardData_, cl::roundUp(items, backwardLocal_), backwardLocal_);
}

void Conv2d::backwardWeights(const cl::Buffer& x, const cl::Buffer& dy, cl::Buffer& dweights, int n) {
  if (shape_.firstInputChannels > 0) throw Error("conv2d " + shape_.describe() + ": a two-input convolution has no backward pass");
  Shape s = shape_;
  s.n = n = detail::callBatch(n, shape_.n, [&] { return "conv2d " + shape_.describe(); });
  detail::requirePassBuffers(ConvPass::BackwardWeights, s, x, dy, dweights, "conv2d");
  if (winogradWeights_) return winogradWeights_->run(x, dy, dweights, n);
  weightGradient_.run(x, dy, dweights, n);
}

}  // namespace clps::nn
