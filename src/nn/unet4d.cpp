// The network of docs/method.md, forward and backward, in order (include/clps/nn/unet4d.hpp):
//   Front4d         the separable 4D front: x [n][b][b][w][w][1] -> skip 1 [n][w][w][f]
//   UNet4d          encoder (pool, convs), bottleneck, decoder (tconv, concat, convs), final 1x1
// Each constructor builds its ops and buffers once, in the order forward() runs them; backward()
// runs the same list in reverse. Layer names are those of ModelConfig::layers() (the weights file's).
#include "clps/nn/unet4d.hpp"

#include <chrono>
#include <type_traits>

#include "clps/nn/activation.hpp"
#include "clps/nn/concat.hpp"
#include "clps/nn/conv2d.hpp"
#include "clps/nn/conv4d_fused.hpp"
#include "clps/nn/layer_shapes.hpp"
#include "clps/nn/maxpool.hpp"
#include "clps/nn/photometric_conv.hpp"
#include "clps/nn/spatial_conv.hpp"
#include "clps/nn/transposed_conv2d.hpp"
#include "clps/runtime/error.hpp"

namespace clps::nn {

void StepTimer::timed(const std::string& name, const std::function<void()>& step) {
  ctx_.finish();
  const auto t0 = std::chrono::steady_clock::now();
  step();
  ctx_.finish();
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  for (auto& t : times_)
    if (t.name == name) {
      t.seconds += seconds;
      return;
    }
  times_.push_back({name, seconds});
}

namespace {
// The layer of the table named `name` (the graph below asks by the names of model_config.hpp).
const LayerSpec& specOf(const std::vector<LayerSpec>& layers, const std::string& name) {
  for (const auto& l : layers)
    if (l.name == name) return l;
  throw clps::Error("UNet4d: internal error, no layer " + name + " in the layer table");
}
}  // namespace

// ---------------------------------------------------------------------------------------------
// The separable 4D front

// One (conv{k}_obs, conv{k}_spatial) pair at neighbourhood side s:
//   x [n][s][s][w][w][cin] -> z [n][s][s][w][w][f] -> y = relu(spatial(z)) [n][s-2][s-2][w][w][f]
struct Front4d::Pair {
  std::string photometricName, spatialName;
  LayerParams photometricParams, spatialParams;
  // The first pair (cin = 1): both convolutions as one op each way; z and dz never exist.
  std::unique_ptr<FusedConv4d> fused;
  std::unique_ptr<FirstConv4dBackward> fusedBackward;
  // A later pair at one output position (s = 3): one op each way, no z or dz either.
  std::unique_ptr<CombinedConv4d> combined;
  // Other pairs (tiles): the two ops, z and (training) dz in memory.
  std::unique_ptr<PhotometricConv> photometric;
  std::unique_ptr<SpatialConv> spatialConv;
  cl::Buffer z, dz;
  cl::Buffer y, dy;            // dy: d loss / d y, then in place d loss / d (pre-ReLU output)
  std::unique_ptr<Relu> relu;  // training: ReLU's backward
};

Front4d::Front4d(cl::Context& ctx, const ModelConfig& config, int batch, int side, bool training,
                 const LayerParamsOf& params)
    : idle_(ctx) {
  config.validate();
  if (batch < 1 || side < config.b)
    throw clps::Error("Front4d: batch must be >= 1 and side >= b = " + std::to_string(config.b) + ", got " +
                      std::to_string(batch) + " and " + std::to_string(side));
  const int n = batch, w = config.w, pairs = (config.b - 1) / 2;
  const std::vector<LayerSpec> layers = config.layers();
  auto floats = [&](size_t count) { return cl::Buffer(ctx, count * sizeof(float)); };
  for (int k = 1, s = side; k <= pairs; ++k, s -= 2) {
    auto p = std::make_unique<Pair>();
    p->photometricName = "conv" + std::to_string(k) + "_obs";
    p->spatialName = "conv" + std::to_string(k) + "_spatial";
    p->photometricParams = params(p->photometricName);
    p->spatialParams = params(p->spatialName);
    const LayerSpec &photometricLayer = specOf(layers, p->photometricName),
                    &spatialLayer = specOf(layers, p->spatialName);
    const PhotometricConvShape photometricShape = photometricConvShape(photometricLayer, n, s);
    const SpatialConvShape spatialShape = spatialConvShape(spatialLayer, n, s);
    const size_t outCount = spatialShape.outputCount();
    const PairForm form = pairForm(photometricLayer, s);
    if (form == PairForm::Fused) {  // one input channel (the first pair): the fused forms
      const FusedConv4dShape shape = fusedConv4dShape(photometricLayer, spatialLayer, n, s);
      p->fused = std::make_unique<FusedConv4d>(ctx, shape);
      if (training) p->fusedBackward = std::make_unique<FirstConv4dBackward>(ctx, shape);
    } else if (form == PairForm::Combined) {  // one output position: fewer multiply-adds
      p->combined = std::make_unique<CombinedConv4d>(ctx, fusedConv4dShape(photometricLayer, spatialLayer, n, s));
    } else {  // a tile: the two ops share each position's photometric output among its neighbours
      p->photometric = std::make_unique<PhotometricConv>(ctx, photometricShape);
      p->spatialConv = std::make_unique<SpatialConv>(ctx, spatialShape);
      p->z = floats(p->photometric->shape().outputCount());
      if (training) p->dz = floats(p->photometric->shape().outputCount());
    }
    p->y = floats(outCount);
    if (training) {
      p->dy = floats(outCount);
      p->relu = std::make_unique<Relu>(ctx, outCount);
    }
    pairs_.push_back(std::move(p));
  }
  inputCount_ = static_cast<size_t>(n) * side * side * w * w;
}

Front4d::~Front4d() = default;

size_t Front4d::inputCount() const { return inputCount_; }
Front4d::PairForm Front4d::pairForm(const LayerSpec& photometric, int side) {
  if (photometric.cin == 1) return PairForm::Fused;
  return side == 3 ? PairForm::Combined : PairForm::TwoOps;
}

size_t Front4d::outputCount() const { return pairs_.back()->y.bytes() / sizeof(float); }
const cl::Buffer& Front4d::output() const { return pairs_.back()->y; }
cl::Buffer& Front4d::gradOutput() { return pairs_.back()->dy; }

void Front4d::forward(const cl::Buffer& x, StepTimer* timer) {
  StepTimer& t = timer ? *timer : idle_;
  const cl::Buffer* in = &x;
  for (auto& p : pairs_) {
    if (p->fused) {
      t.run(p->spatialName, "forward (fused with photometric)",
            [&] { p->fused->forward(*in, p->photometricParams.weights, p->spatialParams.weights, p->y); });
    } else if (p->combined) {
      t.run(p->spatialName, "forward (combined with photometric)",
            [&] { p->combined->forward(*in, p->photometricParams.weights, p->spatialParams.weights, p->y); });
    } else {
      t.run(p->photometricName, "forward", [&] { p->photometric->forward(*in, p->photometricParams.weights, p->z); });
      t.run(p->spatialName, "forward", [&] { p->spatialConv->forward(p->z, p->spatialParams.weights, p->y); });
    }
    in = &p->y;
  }
}

void Front4d::backward(const cl::Buffer& x, StepTimer* timer) {
  if (!pairs_.front()->relu) throw clps::Error("Front4d::backward: the front was built for inference");
  StepTimer& t = timer ? *timer : idle_;
  for (size_t k = pairs_.size(); k-- > 0;) {
    Pair& p = *pairs_[k];
    const cl::Buffer& in = k == 0 ? x : pairs_[k - 1]->y;
    cl::Buffer* dIn = k == 0 ? nullptr : &pairs_[k - 1]->dy;  // the observation maps need none
    if (p.fused) {
      t.run(p.spatialName, "backward (fused with photometric)", [&] {
        p.relu->backward(p.y, p.dy, p.dy);
        p.fusedBackward->backward(in, p.dy, p.photometricParams.weights, p.spatialParams.weights,
                                  p.photometricParams.gradients, p.spatialParams.gradients);
      });
    } else if (p.combined) {
      t.run(p.spatialName, "backward (combined with photometric)", [&] {
        p.relu->backward(p.y, p.dy, p.dy);
        p.combined->backward(in, p.dy, p.photometricParams.weights, p.spatialParams.weights, dIn,
                             p.photometricParams.gradients, p.spatialParams.gradients);
      });
    } else {
      t.run(p.spatialName, "backward", [&] {
        p.relu->backward(p.y, p.dy, p.dy);
        p.spatialConv->backwardWeights(p.z, p.dy, p.spatialParams.gradients);
        p.spatialConv->backwardData(p.dy, p.spatialParams.weights, p.dz);
      });
      t.run(p.photometricName, "backward", [&] {
        p.photometric->backwardWeights(in, p.dz, p.photometricParams.gradients);
        if (dIn) p.photometric->backwardData(p.dz, p.photometricParams.weights, *dIn);
      });
    }
  }
}

const cl::Buffer* Front4d::activation(const std::string& layerName) const {
  for (const auto& p : pairs_) {
    if (layerName == p->spatialName) return &p->y;
    if (layerName == p->photometricName) {
      if (!p->photometric)
        throw clps::Error("Front4d: layer " + layerName + " keeps no activation (its pair runs as one 4D convolution)");
      return &p->z;
    }
  }
  return nullptr;
}

// ---------------------------------------------------------------------------------------------
// The U-Net

// A weighted 2D layer (Conv2d or TransposedConv2d): x -> y = [relu](op(x)). Its input x and the
// gradient w.r.t. it, dx, are the producer's y and dy (dx null: not needed).
template <class Op>
struct UNet4d::Layer {
  std::string name;
  std::unique_ptr<Op> op;
  LayerParams params;
  const cl::Buffer* x = nullptr;
  const cl::Buffer* x2 = nullptr;  // inference, a decoder's first convolution: the skip tensor, x ++ x2 its input
  cl::Buffer* dx = nullptr;
  cl::Buffer y, dy;            // dy: d loss / d y, then in place d loss / d (pre-ReLU output)
  std::unique_ptr<Relu> relu;  // training with a ReLU: its backward

  void forward(StepTimer& t) {
    t.run(name, "forward", [&] {
      if constexpr (std::is_same_v<Op, Conv2d>)
        if (x2) return op->forward(*x, *x2, params.weights, y);
      op->forward(*x, params.weights, y);
    });
  }
  void backward(StepTimer& t) {
    t.run(name, "backward", [&] {
      if (relu) relu->backward(y, dy, dy);
      op->backwardWeights(*x, dy, params.gradients);
      if (dx) op->backwardData(dy, params.weights, *dx);
    });
  }
};

// Encoder level l (l = B: the bottleneck): pooled = maxpool(skip l), then convolutions.
struct UNet4d::EncoderLevel {
  std::string poolName;  // "pool<l>"
  std::unique_ptr<MaxPool2x2> pool;
  const cl::Buffer* skip = nullptr;  // the level's input, skip l
  cl::Buffer* dSkip = nullptr;
  cl::Buffer pooled, dPooled;
  std::vector<Layer<Conv2d>> convs;
};

// Decoder level l: joined = concat(relu(tconv(previous)), skip l), then convolutions. In
// inference the join is never stored: the first convolution reads its two parts (Conv2d's
// two-input forward); training keeps joined for the weight gradient.
struct UNet4d::DecoderLevel {
  std::string concatName;  // "concat<l>"
  Layer<TransposedConv2d> up;
  std::unique_ptr<ChannelConcat> concat;  // training only
  const cl::Buffer* skip = nullptr;
  cl::Buffer* dSkip = nullptr;
  cl::Buffer joined, dJoined;
  std::vector<Layer<Conv2d>> convs;
};

UNet4d::~UNet4d() = default;

size_t UNet4d::inputCount() const {
  const size_t perSample = mode_ == Mode::FeaturesInference ? static_cast<size_t>(config_.w) * config_.w * config_.f
                                                             : static_cast<size_t>(config_.b) * config_.b * config_.w * config_.w;
  return batch_ * perSample;
}
size_t UNet4d::heatmapCount() const { return static_cast<size_t>(batch_) * config_.w * config_.w; }

// The output of a built part of the graph and the gradient w.r.t. it (null: none is needed).
struct UNet4d::Activation {
  const cl::Buffer* y = nullptr;
  cl::Buffer* dy = nullptr;
};

// Builds the U-Net's weighted layers in forward order, each by the name of the layer table that
// the graph expects at that point, and counts them (checked against the table at the end).
struct UNet4d::Builder {
  UNet4d& net;
  bool training;
  size_t used = 0;

  cl::Buffer floats(size_t count) const { return cl::Buffer(net.ctx_, count * sizeof(float)); }
  cl::Buffer gradFloats(size_t count) const { return training ? floats(count) : cl::Buffer(); }
  // The layer `name`, running `op` on `in`: y = [relu](op(in.y)).
  template <class Op>
  Layer<Op> layer(const std::string& name, std::unique_ptr<Op> op, Activation in, size_t outCount) {
    Layer<Op> l;
    l.name = name;
    l.op = std::move(op);
    l.params = net.params(name);
    l.x = in.y;
    l.dx = training ? in.dy : nullptr;
    l.y = floats(outCount);
    l.dy = gradFloats(outCount);
    if (specOf(net.layers_, name).relu && training) l.relu = std::make_unique<Relu>(net.ctx_, outCount);
    ++used;
    return l;
  }
  // The 3x3 or 1x1 convolution `name` on `in` at spatial size `size`; with `second` (inference),
  // on in.y's channels followed by second's, read from the two tensors.
  Layer<Conv2d> conv(const std::string& name, Activation in, int size, const cl::Buffer* second = nullptr,
                     int firstChannels = 0) {
    Conv2dShape s = conv2dShape(specOf(net.layers_, name), net.batch_);
    if (s.h != size) throw clps::Error("UNet4d: internal error, " + name + " at size " + std::to_string(size));
    if (second) s.firstInputChannels = firstChannels;
    Layer<Conv2d> l = layer(name, std::make_unique<Conv2d>(net.ctx_, s), in, s.outputCount());
    l.x2 = second;
    return l;
  }
  // The 3x3 stride-2 transposed convolution `name` on `in` at input size `size`.
  Layer<TransposedConv2d> tconv(const std::string& name, Activation in, int size) {
    const TransposedConv2dShape s = transposedConv2dShape(specOf(net.layers_, name), net.batch_);
    if (s.h != size) throw clps::Error("UNet4d: internal error, " + name + " at size " + std::to_string(size));
    return layer(name, std::make_unique<TransposedConv2d>(net.ctx_, s), in, s.outputCount());
  }
  // convsPerLevel convolutions <prefix>conv1, conv2, ... on `in` at size `size`, into `level`;
  // returns the last one's output.
  // With `second`, the first one reads in.y ++ second (firstChannels of in.y).
  Activation convs(const std::string& prefix, Activation in, int size, std::vector<Layer<Conv2d>>& level,
                   const cl::Buffer* second = nullptr, int firstChannels = 0) {
    level.reserve(net.config_.convsPerLevel);  // no reallocation: the next layer points into it
    for (int c = 1; c <= net.config_.convsPerLevel; ++c) {
      level.push_back(conv(prefix + "conv" + std::to_string(c), in, size, c == 1 ? second : nullptr, firstChannels));
      in = {&level.back().y, &level.back().dy};
    }
    return in;
  }
};

UNet4d::UNet4d(cl::Context& ctx, const ModelConfig& config, int batch, Mode mode)
    : ctx_(ctx), config_(config), batch_(batch), mode_(mode), layers_(config.layers()), timer_(ctx) {
  if (batch < 1) throw clps::Error("UNet4d: batch must be >= 1");
  allocateParameters();
  Builder b{*this, mode == Mode::Training};
  const Activation skip1 = buildFront(b);                  // 1. the 4D front
  const Activation bottleneck = buildEncoder(b, skip1);    // 2-3. encoder, bottleneck
  const Activation decoded = buildDecoder(b, bottleneck);  // 4. decoder
  // 5. final_1x1: f -> 1, no ReLU: the heat-map [n][w][w].
  final_ = std::make_unique<Layer<Conv2d>>(b.conv("final_1x1", decoded, config.w));
  if (b.used != layers_.size()) throw clps::Error("UNet4d: internal error, layer table and graph disagree");
}

// The flat weight and gradient buffers, zeroed; each layer's block starts at the device's
// base-address alignment, so that params() can view it as a buffer of its own.
void UNet4d::allocateParameters() {
  const size_t align = std::max<size_t>(ctx_.device().memBaseAddrAlignBytes / sizeof(float), 1);
  for (const auto& l : layers_) {
    deviceOffsets_.push_back(deviceCount_);
    deviceCount_ = cl::roundUp(deviceCount_ + l.weightCount(), align);
  }
  weights_ = cl::Buffer(ctx_, deviceCount_ * sizeof(float));
  gradients_ = cl::Buffer(ctx_, deviceCount_ * sizeof(float));
  weights_.fillZero();
  gradients_.fillZero();
}

// 1. The 4D front; its output is skip 1 [n][w][w][f] (FeaturesInference: the input is skip 1).
UNet4d::Activation UNet4d::buildFront(Builder& b) {
  b.used += 2 * ((config_.b - 1) / 2);
  if (mode_ == Mode::FeaturesInference) return {&input_, nullptr};
  front_ = std::make_unique<Front4d>(ctx_, config_, batch_, config_.b, b.training, layerParams());
  return {&front_->output(), b.training ? &front_->gradOutput() : nullptr};
}

// 2-3. Encoder levels l = 1 .. B-1 (enc<l>_conv<c>) and the bottleneck l = B (bott_conv<c>):
// maxpool skip l, then convsPerLevel 3x3 convolutions + ReLU; each level's output is skip l+1.
// Returns the bottleneck's output.
UNet4d::Activation UNet4d::buildEncoder(Builder& b, Activation skip) {
  int size = config_.w, channels = config_.f;
  for (int l = 1; l <= config_.levels; ++l) {
    auto level = std::make_unique<EncoderLevel>();
    level->poolName = "pool" + std::to_string(l);
    level->pool = std::make_unique<MaxPool2x2>(ctx_, ImageShape{batch_, size, size, channels});
    level->skip = skip.y;
    level->dSkip = skip.dy;
    level->pooled = b.floats(level->pool->outShape().count());
    level->dPooled = b.gradFloats(level->pool->outShape().count());
    size /= 2;
    const std::string prefix = l < config_.levels ? "enc" + std::to_string(l) + "_" : "bott_";
    const Activation out = b.convs(prefix, {&level->pooled, &level->dPooled}, size, level->convs);
    channels = level->convs.back().op->shape().cout;
    skip = {out.y, b.training ? out.dy : nullptr};
    encoder_.push_back(std::move(level));
  }
  return skip;
}

// 4. Decoder levels l = B .. 1: dec<l>_tconv (3x3 stride 2 + ReLU) to f*2^(l-1) channels,
// concatenated with skip l, then convsPerLevel 3x3 convolutions + ReLU (dec<l>_conv<c>).
// Returns the last convolution's output.
UNet4d::Activation UNet4d::buildDecoder(Builder& b, Activation in) {
  int size = encoder_.back()->convs.back().op->shape().h;  // the bottleneck's
  for (int l = config_.levels; l >= 1; --l) {
    auto level = std::make_unique<DecoderLevel>();
    level->up = b.tconv("dec" + std::to_string(l) + "_tconv", in, size);
    size *= 2;
    const EncoderLevel& matching = *encoder_[l - 1];  // its input is skip l
    level->skip = matching.skip;
    level->dSkip = matching.dSkip;
    level->concatName = "concat" + std::to_string(l);
    const std::string prefix = "dec" + std::to_string(l) + "_";
    const int upChannels = level->up.op->shape().cout;
    if (b.training) {
      const ImageShape half{batch_, size, size, upChannels};
      level->concat = std::make_unique<ChannelConcat>(ctx_, half, half);
      level->joined = b.floats(level->concat->outShape().count());
      level->dJoined = b.gradFloats(level->concat->outShape().count());
      in = b.convs(prefix, {&level->joined, &level->dJoined}, size, level->convs);
    } else {
      in = b.convs(prefix, {&level->up.y, nullptr}, size, level->convs, level->skip, upChannels);
    }
    decoder_.push_back(std::move(level));
  }
  return in;
}

void UNet4d::forward(const cl::Buffer& input) {
  if (input.bytes() < inputCount() * sizeof(float))
    throw clps::Error("UNet4d::forward: input buffer holds " + std::to_string(input.bytes() / 4) + " floats, need " +
                      std::to_string(inputCount()));
  input_ = input;
  if (front_) front_->forward(input, &timer_);  // 1. -> skip 1
  for (auto& level : encoder_) {                 // 2-3. encoder, bottleneck
    timer_.run(level->poolName, "forward", [&] { level->pool->forward(*level->skip, level->pooled); });
    for (auto& conv : level->convs) conv.forward(timer_);
  }
  for (auto& level : decoder_) {  // 4. decoder
    level->up.forward(timer_);
    if (level->concat)
      timer_.run(level->concatName, "forward", [&] { level->concat->forward(level->up.y, *level->skip, level->joined); });
    for (auto& conv : level->convs) conv.forward(timer_);
  }
  final_->forward(timer_);  // 5. the heat-map
}

void UNet4d::backward(const cl::Buffer& gradHeatmap) {
  if (mode_ != Mode::Training) throw clps::Error("UNet4d::backward: the network was built for inference");
  final_->dy.copyFrom(gradHeatmap, heatmapCount() * sizeof(float));
  final_->backward(timer_);  // 5.
  for (auto level = decoder_.rbegin(); level != decoder_.rend(); ++level) {  // 4. decoder, l = 1 .. B
    auto& d = **level;
    for (auto conv = d.convs.rbegin(); conv != d.convs.rend(); ++conv) conv->backward(timer_);
    // The decoder's use of skip l comes last in the forward pass, so its backward runs first and
    // overwrites d skip; the pool's backward then accumulates into it.
    timer_.run(d.concatName, "backward", [&] { d.concat->backward(d.dJoined, d.up.dy, *d.dSkip, false); });
    d.up.backward(timer_);
  }
  for (auto level = encoder_.rbegin(); level != encoder_.rend(); ++level) {  // 3-2. bottleneck, encoder
    auto& e = **level;
    for (auto conv = e.convs.rbegin(); conv != e.convs.rend(); ++conv) conv->backward(timer_);
    timer_.run(e.poolName, "backward", [&] { e.pool->backward(*e.skip, e.dPooled, *e.dSkip, true); });
  }
  front_->backward(input_, &timer_);  // 1.
}

const cl::Buffer& UNet4d::heatmap() const { return final_->y; }

void UNet4d::setWeights(const std::vector<float>& dense) {
  if (dense.size() != config_.parameterCount())
    throw clps::Error("UNet4d::setWeights: " + std::to_string(dense.size()) + " values for a model of " +
                      std::to_string(config_.parameterCount()) + " parameters (" + config_.describe() + ")");
  weights_.write(deviceFromDense(dense));
}

std::vector<float> UNet4d::denseFromDevice(const std::vector<float>& deviceLayout) const {
  if (deviceLayout.size() != deviceCount_) throw clps::Error("UNet4d::denseFromDevice: wrong size");
  std::vector<float> dense(config_.parameterCount());
  for (size_t i = 0; i < layers_.size(); ++i)
    std::copy_n(deviceLayout.begin() + deviceOffsets_[i], layers_[i].weightCount(), dense.begin() + layers_[i].weightOffset);
  return dense;
}

std::vector<float> UNet4d::deviceFromDense(const std::vector<float>& dense) const {
  if (dense.size() != config_.parameterCount()) throw clps::Error("UNet4d::deviceFromDense: wrong size");
  std::vector<float> device(deviceCount_, 0.0f);
  for (size_t i = 0; i < layers_.size(); ++i)
    std::copy_n(dense.begin() + layers_[i].weightOffset, layers_[i].weightCount(), device.begin() + deviceOffsets_[i]);
  return device;
}

std::vector<float> UNet4d::weights() const { return denseFromDevice(weights_.readAll<float>()); }
std::vector<float> UNet4d::gradients() const { return denseFromDevice(gradients_.readAll<float>()); }

LayerParams UNet4d::params(const std::string& layerName) const {
  for (size_t i = 0; i < layers_.size(); ++i)
    if (layers_[i].name == layerName) {
      const size_t offset = deviceOffsets_[i] * sizeof(float), bytes = layers_[i].weightCount() * sizeof(float);
      return {weights_.view(offset, bytes), gradients_.view(offset, bytes)};
    }
  throw clps::Error("UNet4d: no layer named " + layerName);
}

LayerParamsOf UNet4d::layerParams() const {
  return [this](const std::string& layerName) { return params(layerName); };
}

const cl::Buffer& UNet4d::activation(const std::string& layerName) const {
  if (front_)
    if (const cl::Buffer* a = front_->activation(layerName)) return *a;
  for (const auto& e : encoder_)
    for (const auto& c : e->convs)
      if (c.name == layerName) return c.y;
  for (const auto& d : decoder_) {
    if (d->up.name == layerName) return d->up.y;
    for (const auto& c : d->convs)
      if (c.name == layerName) return c.y;
  }
  if (final_->name == layerName) return final_->y;
  throw clps::Error("UNet4d: no layer named " + layerName);
}

}  // namespace clps::nn
