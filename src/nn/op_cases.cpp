// Every op of the network as an OpCase (clps/nn/op_cases.hpp): its tensors, its passes' FLOP,
// bytes and references, and how each pass runs on the device. Adding an op (or a variant of
// one) is adding its function here.
#include "clps/nn/op_cases.hpp"

#include <cmath>
#include <memory>
#include <type_traits>
#include <utility>

#include "clps/nn/activation.hpp"
#include "clps/nn/concat.hpp"
#include "clps/nn/heatmap.hpp"
#include "clps/nn/maxpool.hpp"
#include "clps/nn/rmsprop.hpp"
#include "clps/runtime/error.hpp"

namespace clps::nn {
namespace {

using Tensors = std::vector<HostTensor>;
using In = std::vector<const HostTensor*>;
using Buffers = std::vector<const cl::Buffer*>;
using Outputs = std::vector<cl::Buffer*>;

OpTensor batched(const std::string& name, size_t count, float scale = 1) { return {name, count, true, scale, {}}; }
OpTensor weights(const std::string& name, size_t count, float scale) { return {name, count, false, scale, {}}; }

// 1 / sqrt(fan-in) of a layer whose weights have `count` elements for `cout` outputs, unless
// the caller chose a scale.
float weightScaleOf(float chosen, size_t count, int cout) {
  return chosen > 0 ? chosen : 1.f / std::sqrt(static_cast<float>(count / static_cast<size_t>(cout)));
}

template <class Shape>
Shape atBatch(Shape s, int n) {
  s.n = n;
  return s;
}

// The kernels' build options of a pass, for the ops that say them.
template <class Op, class = void>
struct SaysOptions : std::false_type {};
template <class Op>
struct SaysOptions<Op, std::void_t<decltype(std::declval<const Op&>().forwardOptions())>> : std::true_type {};
template <class Op>
std::string optionsOf(const Op& op, ConvPass pass) {
  if constexpr (SaysOptions<Op>::value) {
    return pass == ConvPass::Forward        ? op.forwardOptions()
           : pass == ConvPass::BackwardData ? op.backwardDataOptions()
                                            : op.backwardWeightsOptions();
  } else {
    (void)op, (void)pass;
    return "";
  }
}

template <class Shape>
using Reference = std::vector<double> (*)(const Shape&, const std::vector<double>&, const std::vector<double>&);

// An op of the op convention (op.hpp): x, w, dy in; forward(x, w) -> y, backwardData(dy, w) -> dx,
// backwardWeights(x, dy) -> dw.
template <class Op, class Shape>
OpCase threePasses(std::string family, const Shape& s, float weightScale, nlohmann::json shape, Reference<Shape> forward,
                   Reference<Shape> backwardData, Reference<Shape> backwardWeights) {
  s.validate();
  OpCase c;
  c.family = std::move(family);
  c.describe = s.describe();
  c.shape = std::move(shape);
  c.shape["describe"] = c.describe;
  c.n = s.n;
  c.inputs = {batched("x", s.inputCount()), weights("w", s.weightCount(), weightScaleOf(weightScale, s.weightCount(), s.cout)),
              batched("dy", s.outputCount())};
  auto pass = [&](ConvPass p, std::vector<std::string> reads, OpTensor out, Reference<Shape> ref) {
    return OpPass{convPassName(p), std::move(reads), {std::move(out)}, {},
                  p == ConvPass::Forward ? kForwardTol : kBackwardTol, s.flops(p), s.bytes(p),
                  [s, ref](const In& in, int n) { return Tensors{ref(atBatch(s, n), *in[0], *in[1])}; }};
  };
  c.passes = {pass(ConvPass::Forward, {"x", "w"}, batched("y", s.outputCount()), forward),
              pass(ConvPass::BackwardData, {"dy", "w"}, batched("dx", s.inputCount()), backwardData),
              pass(ConvPass::BackwardWeights, {"x", "dy"}, weights("dw", s.weightCount(), 1), backwardWeights)};
  c.build = [s](cl::Context& ctx) {
    auto op = std::make_shared<Op>(ctx, s);
    return std::vector<PassRunner>{
        {[op](const Buffers& in, const Outputs& out, int n) { op->forward(*in[0], *in[1], *out[0], n); },
         optionsOf(*op, ConvPass::Forward)},
        {[op](const Buffers& in, const Outputs& out, int n) { op->backwardData(*in[0], *in[1], *out[0], n); },
         optionsOf(*op, ConvPass::BackwardData)},
        {[op](const Buffers& in, const Outputs& out, int n) { op->backwardWeights(*in[0], *in[1], *out[0], n); },
         optionsOf(*op, ConvPass::BackwardWeights)}};
  };
  return c;
}

nlohmann::json shapeJson(const PhotometricConvShape& s) {
  return {{"op", "photometric_conv"}, {"n", s.n},       {"bh", s.bh},         {"bw", s.bw},
          {"w", s.w},                 {"cin", s.cin},   {"cout", s.cout},     {"planes", s.planes}};
}
nlohmann::json shapeJson(const SpatialConvShape& s) {
  return {{"op", "spatial_conv"}, {"n", s.n},       {"bh", s.bh},     {"bw", s.bw},
          {"w", s.w},             {"cin", s.cin},   {"cout", s.cout}, {"relu", s.relu}};
}
nlohmann::json shapeJson(const FusedConv4dShape& s, const char* op) {
  return {{"op", op},       {"n", s.n}, {"bh", s.bh},     {"bw", s.bw},     {"w", s.w},
          {"cin", s.cin},   {"f", s.f}, {"cout", s.cout}, {"relu", s.relu}, {"describe", s.describe()}};
}

// The pair's inputs: x, the two weights (Glorot scale of each op unless chosen) and, with a
// backward, dy.
std::vector<OpTensor> pairInputs(const FusedConv4dShape& s, float weightScale, bool backward) {
  std::vector<OpTensor> t = {
      batched("x", s.photometric().inputCount()),
      weights("wo", s.photometric().weightCount(), weightScaleOf(weightScale, s.photometric().weightCount(), s.f)),
      weights("ws", s.spatial().weightCount(), weightScaleOf(weightScale, s.spatial().weightCount(), s.cout))};
  if (backward) t.push_back(batched("dy", s.spatial().outputCount()));
  return t;
}

}  // namespace

OpCase conv2dCase(const Conv2dShape& s, float weightScale) {
  return threePasses<Conv2d>(s.kernel == 3 ? "conv2d_3x3" : "conv2d_1x1", s, weightScale,
                             {{"n", s.n}, {"h", s.h}, {"w", s.w}, {"cin", s.cin}, {"cout", s.cout}, {"relu", s.relu}},
                             ref::conv2dForward, ref::conv2dBackwardData, ref::conv2dBackwardWeights);
}

OpCase winogradConv2dCase(const Conv2dShape& s, int tile, float weightScale) {
  OpCase c = conv2dCase(s, weightScale);
  c.family = "conv2d_3x3_winograd_f" + std::to_string(tile);
  for (OpPass& p : c.passes)
    p.tol = p.name == convPassName(ConvPass::BackwardWeights) ? detail::winogradWeightTolerance(p.tol, tile)
                                                              : detail::winogradTolerance(p.tol, tile);
  return c;
}

OpCase transposedConv2dCase(const TransposedConv2dShape& s, float weightScale) {
  return threePasses<TransposedConv2d>(
      "tconv2d_3x3_s2", s, weightScale,
      {{"n", s.n}, {"h", s.h}, {"w", s.w}, {"cin", s.cin}, {"cout", s.cout}, {"relu", s.relu}},
      ref::transposedConv2dForward, ref::transposedConv2dBackwardData, ref::transposedConv2dBackwardWeights);
}

OpCase photometricConvCase(const PhotometricConvShape& s, float weightScale) {
  return threePasses<PhotometricConv>("photometric_conv", s, weightScale, shapeJson(s), ref::photometricConvForward,
                                      ref::photometricConvBackwardData, ref::photometricConvBackwardWeights);
}

OpCase spatialConvCase(const SpatialConvShape& s, float weightScale) {
  return threePasses<SpatialConv>("spatial_conv", s, weightScale, shapeJson(s), ref::spatialConvForward,
                                  ref::spatialConvBackwardData, ref::spatialConvBackwardWeights);
}

OpCase fusedConv4dCase(const FusedConv4dShape& s, bool firstBackward, float weightScale) {
  s.validate();
  if (firstBackward && s.cin != 1) throw clps::Error("fusedConv4dCase: the first pair's backward needs cin = 1");
  OpCase c;
  c.family = "conv4d_fused";
  c.describe = s.describe();
  c.shape = shapeJson(s, "conv4d_fused");
  c.shape["nominal_flop"] = s.flops();  // the two ops'; the cin = 1 path does fewer
  c.n = s.n;
  c.inputs = pairInputs(s, weightScale, firstBackward);
  c.passes.push_back({"forward", {"x", "wo", "ws"}, {batched("y", s.spatial().outputCount())}, {}, kForwardTol,
                      s.cin == 1 ? s.combinedFlops() : s.flops(), s.bytes(), [s](const In& in, int n) {
                        return Tensors{ref::fusedConv4dForward(atBatch(s, n), *in[0], *in[1], *in[2])};
                      }});
  if (firstBackward) {
    // Both weight gradients from x and dy; "replaced_flop": the three passes it replaces (the
    // spatial weight gradient from z, the spatial backwardData, the photometric weight gradient).
    c.shape["replaced_flop"] = s.spatial().flops() + s.flops();
    c.passes.push_back({"backward_first",
                        {"x", "dy", "wo", "ws"},
                        {weights("photometric_weights", s.photometric().weightCount(), 1),
                         weights("spatial_weights", s.spatial().weightCount(), 1)},
                        {},
                        kBackwardTol,
                        s.combinedFlops(),
                        s.bytes(),
                        [s](const In& in, int n) {
                          const auto sn = atBatch(s, n);
                          return Tensors{ref::firstConv4dPhotometricWeightGradient(sn, *in[0], *in[1], *in[3]),
                                         ref::firstConv4dSpatialWeightGradient(sn, *in[0], *in[1], *in[2])};
                        }});
  }
  c.build = [s, firstBackward](cl::Context& ctx) {
    auto fused = std::make_shared<FusedConv4d>(ctx, s);
    std::vector<PassRunner> r = {
        {[fused](const Buffers& in, const Outputs& out, int n) { fused->forward(*in[0], *in[1], *in[2], *out[0], n); }, ""}};
    if (firstBackward) {
      auto first = std::make_shared<FirstConv4dBackward>(ctx, s);
      r.push_back({[first](const Buffers& in, const Outputs& out, int n) {
                     first->backward(*in[0], *in[1], *in[2], *in[3], *out[0], *out[1], n);
                   },
                   ""});
    }
    return r;
  };
  return c;
}

OpCase combinedConv4dCase(const FusedConv4dShape& s, bool backward, float weightScale) {
  s.validate();
  OpCase c;
  c.family = "conv4d_combined";
  c.describe = s.describe();
  c.shape = shapeJson(s, "conv4d_combined");
  c.shape["nominal_flop"] = s.flops();
  c.n = s.n;
  c.inputs = pairInputs(s, weightScale, backward);
  // One pass is a photometric convolution of 9 stacked planes at one output position.
  const double flop = 2.0 * s.n * (s.bh - 2) * (s.bw - 2) * s.w * s.w * 81 * s.cin * s.cout;
  c.passes.push_back({"forward", {"x", "wo", "ws"}, {batched("y", s.spatial().outputCount())}, {}, kForwardTol, flop,
                      s.bytes(), [s](const In& in, int n) {
                        return Tensors{ref::fusedConv4dForward(atBatch(s, n), *in[0], *in[1], *in[2])};
                      }});
  if (backward) {
    c.shape["replaced_flop"] = 2 * s.spatial().flops() + 2 * s.photometric().flops();  // the two ops' backward passes
    c.passes.push_back({"backward",
                        {"x", "dy", "wo", "ws"},
                        {batched("data", s.photometric().inputCount()),
                         weights("photometric_weights", s.photometric().weightCount(), 1),
                         weights("spatial_weights", s.spatial().weightCount(), 1)},
                        {},
                        kBackwardTol,
                        2 * flop,
                        s.bytes(),
                        [s](const In& in, int n) {
                          const auto sn = atBatch(s, n);
                          const auto dz = ref::spatialConvBackwardData(sn.spatial(), *in[1], *in[3]);
                          const auto z = ref::photometricConvForward(sn.photometric(), *in[0], *in[2]);
                          return Tensors{ref::photometricConvBackwardData(sn.photometric(), dz, *in[2]),
                                         ref::photometricConvBackwardWeights(sn.photometric(), *in[0], dz),
                                         ref::spatialConvBackwardWeights(sn.spatial(), z, *in[1])};
                        }});
  }
  c.build = [s, backward](cl::Context& ctx) {
    auto op = std::make_shared<CombinedConv4d>(ctx, s);
    std::vector<PassRunner> r = {
        {[op](const Buffers& in, const Outputs& out, int n) { op->forward(*in[0], *in[1], *in[2], *out[0], n); }, ""}};
    if (backward)
      r.push_back({[op](const Buffers& in, const Outputs& out, int n) {
                     op->backward(*in[0], *in[1], *in[2], *in[3], out[0], *out[1], *out[2], n);
                   },
                   ""});
    return r;
  };
  return c;
}

namespace {
// `c` (forward first) as its forward alone, the reference on the first output row: the cut shape
// of `rows` input rows at batch 1.
template <class Forward, class Shape>
OpCase firstRowOnly(OpCase c, const Shape& s, int rows, size_t weightInputs) {
  if (s.n != 1) throw clps::Error(c.family + ": a tile's check is at batch 1");
  c = firstPasses(std::move(c), 1);
  c.inputs.resize(1 + weightInputs);  // x and the weights: no gradient input
  Shape cut = s;
  cut.bh = rows;
  c.passes[0].reference = [cut, s](const In& in, int) {
    const HostTensor& x = *in[0];
    const HostTensor prefix(x.begin(), x.begin() + static_cast<std::ptrdiff_t>(x.size() / s.bh * cut.bh));
    In cutIn(in);
    cutIn[0] = &prefix;
    return Tensors{Forward{}(cut, cutIn)};
  };
  return c;
}
struct PhotometricForward {
  HostTensor operator()(const PhotometricConvShape& s, const In& in) const {
    return ref::photometricConvForward(s, *in[0], *in[1]);
  }
};
struct SpatialForward {
  HostTensor operator()(const SpatialConvShape& s, const In& in) const { return ref::spatialConvForward(s, *in[0], *in[1]); }
};
struct FusedForward {
  HostTensor operator()(const FusedConv4dShape& s, const In& in) const {
    return ref::fusedConv4dForward(s, *in[0], *in[1], *in[2]);
  }
};
}  // namespace

// A photometric convolution keeps the spatial rows; a spatial one (and a pair) is a 3 x 3 'valid'
// convolution over them.
OpCase tileForwardCase(const PhotometricConvShape& s) {
  return firstRowOnly<PhotometricForward>(photometricConvCase(s), s, 1, 1);
}
OpCase tileForwardCase(const SpatialConvShape& s) { return firstRowOnly<SpatialForward>(spatialConvCase(s), s, 3, 1); }
OpCase tileForwardCase(const FusedConv4dShape& s) {
  return firstRowOnly<FusedForward>(fusedConv4dCase(s, false), s, 3, 2);
}

OpCase maxPoolCase(const ImageShape& in) {
  const ImageShape out{in.n, in.h / 2, in.w / 2, in.c};
  OpCase c;
  c.family = "maxpool2x2";
  c.describe = in.str();
  c.shape = {{"n", in.n}, {"h", in.h}, {"w", in.w}, {"c", in.c}};
  c.n = in.n;
  c.callBatch = false;
  const double inBytes = in.bytes(), outBytes = out.bytes();
  c.inputs = {batched("x", in.count()), batched("dy", out.count()), batched("dx0", in.count())};
  c.passes = {{"forward", {"x"}, {batched("y", out.count())}, {}, kForwardTol, 0, inBytes + outBytes,
               [in](const In& t, int) { return Tensors{ref::maxPool2x2Forward(*t[0], in)}; }},
              // Accumulating into the skip's gradient: dx read and written.
              {"backward_accumulate", {"x", "dy"}, {batched("dx", in.count())}, {"dx0"}, kBackwardTol, 0,
               inBytes + outBytes + 2 * inBytes, [in](const In& t, int) {
                 HostTensor dx = *t[2];
                 ref::maxPool2x2Backward(*t[0], *t[1], in, dx, true);
                 return Tensors{dx};
               }}};
  c.build = [in](cl::Context& ctx) {
    auto op = std::make_shared<MaxPool2x2>(ctx, in);
    return std::vector<PassRunner>{{[op](const Buffers& b, const Outputs& o, int) { op->forward(*b[0], *o[0]); }, ""},
                                   {[op](const Buffers& b, const Outputs& o, int) { op->backward(*b[0], *b[1], *o[0], true); }, ""}};
  };
  return c;
}

OpCase concatCase(const ImageShape& a, int cb) {
  const ImageShape b{a.n, a.h, a.w, cb}, y{a.n, a.h, a.w, a.c + cb};
  OpCase c;
  c.family = "concat";
  c.describe = a.str() + " + " + b.str();
  c.shape = {{"n", a.n}, {"h", a.h}, {"w", a.w}, {"ca", a.c}, {"cb", cb}};
  c.n = a.n;
  c.callBatch = false;
  c.inputs = {batched("a", a.count()), batched("b", b.count()), batched("dy", y.count()), batched("db0", b.count())};
  c.passes = {{"forward", {"a", "b"}, {batched("y", y.count())}, {}, kForwardTol, 0, 2.0 * y.bytes(),
               [a, cb](const In& t, int) { return Tensors{ref::concatChannels(*t[0], *t[1], a, cb)}; }},
              // The skip's part added to (its gradient also comes from the pooling).
              {"backward_accumulate_skip", {"dy"}, {batched("da", a.count()), batched("db", b.count())}, {"", "db0"},
               kBackwardTol, 0, y.bytes() + a.bytes() + 2.0 * b.bytes(), [a, cb](const In& t, int) {
                 HostTensor da, db = *t[1];
                 ref::concatChannelsBackward(*t[0], a, cb, da, db, true);
                 return Tensors{da, db};
               }}};
  c.build = [a, b](cl::Context& ctx) {
    auto op = std::make_shared<ChannelConcat>(ctx, a, b);
    return std::vector<PassRunner>{
        {[op](const Buffers& t, const Outputs& o, int) { op->forward(*t[0], *t[1], *o[0]); }, ""},
        {[op](const Buffers& t, const Outputs& o, int) { op->backward(*t[0], *o[0], *o[1], true); }, ""}};
  };
  return c;
}

OpCase reluCase(size_t count) {
  OpCase c;
  c.family = "relu";
  c.describe = std::to_string(count) + " floats";
  c.shape = {{"count", count}};
  c.callBatch = false;
  OpTensor y = batched("y", count);
  y.shape = [](std::vector<float>& v) {
    for (auto& x : v) x = std::max(x, 0.0f);  // a forward output
  };
  c.inputs = {y, batched("dy", count)};
  c.passes = {{"backward", {"y", "dy"}, {batched("dx", count)}, {}, kBackwardTol, static_cast<double>(count),
               3.0 * count * sizeof(float), [](const In& t, int) { return Tensors{ref::reluBackward(*t[0], *t[1])}; }}};
  c.build = [count](cl::Context& ctx) {
    auto op = std::make_shared<Relu>(ctx, count);
    return std::vector<PassRunner>{{[op](const Buffers& t, const Outputs& o, int) { op->backward(*t[0], *t[1], *o[0]); }, ""}};
  };
  return c;
}

namespace {
// Normals [n][3] for the heat-map ops: unit vectors in the upper hemisphere (a draw in the cube).
void toUnitNormals(std::vector<float>& v) {
  for (size_t i = 0; i + 2 < v.size(); i += 3) {
    v[i + 2] = std::abs(v[i + 2]) + 0.1f;
    const float norm = std::sqrt(v[i] * v[i] + v[i + 1] * v[i + 1] + v[i + 2] * v[i + 2]);
    for (int k = 0; k < 3; ++k) v[i + k] /= norm;
  }
}

// The heat-map head's cases: [n][w][w] maps at the built batch only.
OpCase heatmapHead(int n, int w) {
  OpCase c;
  c.family = "heatmap";
  c.describe = "n=" + std::to_string(n) + " w=" + std::to_string(w);
  c.shape = {{"n", n}, {"w", w}};
  c.n = n;
  c.callBatch = false;
  return c;
}
}  // namespace

OpCase heatmapLossCase(int n, int w) {
  const size_t cells = static_cast<size_t>(n) * w * w;
  OpCase c = heatmapHead(n, w);
  OpTensor normals = batched("normals", 3 * static_cast<size_t>(n));
  normals.shape = toUnitNormals;
  c.inputs = {batched("pred", cells), normals};
  c.passes = {{"mse_loss_and_gradient", {"pred", "normals"}, {batched("grad", cells), weights("loss", 1, 1)}, {},
               kBackwardTol, 0, 2.0 * cells * sizeof(float), [n, w](const In& t, int) {
                 HostTensor grad;
                 const double loss = ref::heatmapLoss(*t[0], *t[1], n, w, &grad);
                 return Tensors{grad, {loss}};
               }}};
  c.build = [n, w](cl::Context& ctx) {
    auto op = std::make_shared<HeatmapLoss>(ctx, n, w);
    return std::vector<PassRunner>{{[op](const Buffers& t, const Outputs& o, int) {
                                      op->forwardBackward(*t[0], *t[1], *o[0]);
                                      o[1]->copyFrom(op->lossBuffer(), sizeof(float));
                                    },
                                    ""}};
  };
  return c;
}

OpCase heatmapDecodeCase(int n, int w) {
  const size_t cells = static_cast<size_t>(n) * w * w;
  OpCase c = heatmapHead(n, w);
  c.inputs = {batched("maps", cells)};
  c.passes = {{"decode", {"maps"}, {batched("normals", 3 * static_cast<size_t>(n))}, {}, kBackwardTol, 0,
               4.0 * cells, [n, w](const In& t, int) {
                 HostTensor normals;
                 for (int k = 0; k < n; ++k)
                   for (double v : ref::decodeHeatmap(t[0]->data() + static_cast<size_t>(k) * w * w, w)) normals.push_back(v);
                 return Tensors{normals};
               }}};
  c.build = [n, w](cl::Context& ctx) {
    auto op = std::make_shared<HeatmapDecoder>(ctx, n, w);
    return std::vector<PassRunner>{{[op](const Buffers& t, const Outputs& o, int) { op->decode(*t[0], *o[0]); }, ""}};
  };
  return c;
}

OpCase rmspropCase(size_t count, float learningRate) {
  OpCase c;
  c.family = "rmsprop";
  c.describe = std::to_string(count) + " parameters";
  c.shape = {{"parameters", count}};
  c.callBatch = false;
  c.inputs = {batched("grads", count), batched("params0", count)};
  // From a zero mean-square state: reads params, grads, ms; writes params, ms.
  c.passes = {{"update", {"grads"}, {batched("params", count)}, {"params0"}, kForwardTol, 6.0 * count,
               5.0 * count * sizeof(float), [count, learningRate](const In& t, int) {
                 HostTensor params = *t[1], ms(count, 0.0);
                 ref::rmsPropStep(params, *t[0], ms, learningRate);
                 return Tensors{params};
               }}};
  c.build = [count, learningRate](cl::Context& ctx) {
    auto op = std::make_shared<RmsProp>(ctx, count);
    return std::vector<PassRunner>{{[op, learningRate](const Buffers& t, const Outputs& o, int) {
                                      op->step(*o[0], *t[0], learningRate);
                                    },
                                    ""}};
  };
  return c;
}

}  // namespace clps::nn
