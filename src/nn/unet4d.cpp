#include "clps/nn/unet4d.hpp"

#include <chrono>

#include "clps/nn/activation.hpp"
#include "clps/nn/concat.hpp"
#include "clps/nn/conv2d.hpp"
#include "clps/nn/maxpool.hpp"
#include "clps/nn/photometric_conv.hpp"
#include "clps/nn/spatial_conv.hpp"
#include "clps/nn/transposed_conv2d.hpp"
#include "clps/runtime/error.hpp"

namespace clps::nn {

// One weighted layer: its op, its weight views, its output and the gradient w.r.t. that output.
// `input` / `gradInput` point at the producer's buffers (gradInput null: not needed, e.g. for the
// network's input).
struct UNet4d::Node {
  LayerSpec spec;
  std::unique_ptr<PhotometricConv> obs;
  std::unique_ptr<SpatialConv> spatial;
  std::unique_ptr<Conv2d> conv;
  std::unique_ptr<TransposedConv2d> tconv;
  std::unique_ptr<Relu> relu;  // backward of the ReLU fused into the forward pass
  cl::Buffer weights, gradWeights;
  const cl::Buffer* input = nullptr;
  cl::Buffer* gradInput = nullptr;
  cl::Buffer* output = nullptr;
  cl::Buffer* gradOutput = nullptr;
  // The first 4D pair's spatial node: the pair's forward fused (FusedConv4d), from the network
  // input with the photometric node's weights, and in training its backward (FirstConv4dBackward),
  // both weight gradients from the network input and gradOutput. The photometric node then has no
  // op and no output: z and its gradient never reach memory.
  std::unique_ptr<FusedConv4d> fusedForward;
  std::unique_ptr<FirstConv4dBackward> fusedBackward;
  const cl::Buffer* networkInput = nullptr;
  cl::Buffer photometricWeights, photometricGradWeights;

  void forward() {
    if (obs) obs->forward(*input, weights, *output);
    if (fusedForward) fusedForward->forward(*networkInput, photometricWeights, weights, *output);
    if (spatial) spatial->forward(*input, weights, *output);
    if (conv) conv->forward(*input, weights, *output);
    if (tconv) tconv->forward(*input, weights, *output);
  }
  void backward() {
    if (relu) relu->backward(*output, *gradOutput, *gradOutput);  // in place: d pre-activation
    if (obs) {
      obs->backwardWeights(*input, *gradOutput, gradWeights);
      if (gradInput) obs->backwardData(*gradOutput, weights, *gradInput);
    }
    if (fusedBackward)
      fusedBackward->backward(*networkInput, *gradOutput, photometricWeights, weights, photometricGradWeights,
                              gradWeights);
    if (spatial) {
      spatial->backwardWeights(*input, *gradOutput, gradWeights);
      if (gradInput) spatial->backwardData(*gradOutput, weights, *gradInput);
    }
    if (conv) {
      conv->backwardWeights(*input, *gradOutput, gradWeights);
      if (gradInput) conv->backwardData(*gradOutput, weights, *gradInput);
    }
    if (tconv) {
      tconv->backwardWeights(*input, *gradOutput, gradWeights);
      if (gradInput) tconv->backwardData(*gradOutput, weights, *gradInput);
    }
  }
};

UNet4d::~UNet4d() = default;

cl::Buffer& UNet4d::allocate(size_t floats) {
  buffers_.push_back(std::make_unique<cl::Buffer>(ctx_, floats * sizeof(float)));
  return *buffers_.back();
}

size_t UNet4d::inputCount() const {
  const size_t perSample = mode_ == Mode::FeaturesInference ? static_cast<size_t>(config_.w) * config_.w * config_.f
                                                             : static_cast<size_t>(config_.b) * config_.b * config_.w * config_.w;
  return batch_ * perSample;
}
size_t UNet4d::heatmapCount() const { return static_cast<size_t>(batch_) * config_.w * config_.w; }

UNet4d::UNet4d(cl::Context& ctx, const ModelConfig& config, int batch, Mode mode)
    : ctx_(ctx), config_(config), batch_(batch), mode_(mode), layers_(config.layers()) {
  if (batch < 1) throw clps::Error("UNet4d: batch must be >= 1");
  const size_t align = std::max<size_t>(ctx.device().memBaseAddrAlignBytes / sizeof(float), 1);
  for (const auto& l : layers_) {
    deviceOffsets_.push_back(deviceCount_);
    deviceCount_ = cl::roundUp(deviceCount_ + l.weightCount(), align);
  }
  weights_ = cl::Buffer(ctx, deviceCount_ * sizeof(float));
  gradients_ = cl::Buffer(ctx, deviceCount_ * sizeof(float));
  weights_.fillZero();
  gradients_.fillZero();

  const int n = batch, w = config.w;
  const bool training = mode == Mode::Training;
  size_t next = 0;  // index into layers_
  // Gradient buffers exist only when training; in the inference modes every grad pointer is null.
  auto allocateGrad = [&](size_t floats) -> cl::Buffer* { return training ? &allocate(floats) : nullptr; };
  auto makeNode = [&](const cl::Buffer* input, cl::Buffer* gradInput, size_t outFloats, cl::Buffer* gradOutput,
                      bool gradOutputNeeded = true) -> Node& {
    auto node = std::make_unique<Node>();
    node->spec = layers_.at(next);
    node->weights = weights_.view(deviceOffsets_[next] * sizeof(float), node->spec.weightCount() * sizeof(float));
    node->gradWeights = gradients_.view(deviceOffsets_[next] * sizeof(float), node->spec.weightCount() * sizeof(float));
    ++next;
    node->input = input;
    node->gradInput = gradInput;
    node->output = outFloats ? &allocate(outFloats) : nullptr;
    node->gradOutput = gradOutput ? gradOutput : gradOutputNeeded ? allocateGrad(outFloats) : nullptr;
    if (node->spec.relu && training) node->relu = std::make_unique<Relu>(ctx_, outFloats);
    Node* raw = node.get();
    nodes_.push_back(std::move(node));
    steps_.push_back({raw->spec.name, [raw] { raw->forward(); }, [raw] { raw->backward(); }});
    return *raw;
  };

  // --- the separable 4D part: (obs, spatial) pairs, b -> b-2 -> ... -> 1
  cl::Buffer* cur = &input_;
  cl::Buffer* gradCur = nullptr;  // no gradient w.r.t. the data
  int s = config.b, channels = 1;
  // The last spatial output is skip 1; its gradient buffer is shared with the decoder's
  // concatenation (written there) and the first pool's backward (accumulated there).
  std::vector<cl::Buffer*> skip(config.levels + 1), gradSkip(config.levels + 1);
  if (mode == Mode::FeaturesInference) {  // the 4D part runs elsewhere: skip its layers
    while (next < layers_.size() && (layers_[next].kind == LayerKind::PhotometricConv ||
                                     layers_[next].kind == LayerKind::SpatialConv))
      ++next;
    s = 1;
    channels = config.f;
  }
  while (s > 1) {
    const size_t mapsOut = static_cast<size_t>(n) * s * s * w * w;
    // The first pair runs fused in every mode: its input (the observation maps, one channel)
    // needs no gradient, so its backward needs neither z nor dz (FirstConv4dBackward).
    const bool firstPair = cur == &input_ && channels == 1;
    Node& obs = makeNode(cur, gradCur, firstPair ? 0 : mapsOut * config.f, nullptr, !firstPair);
    if (!firstPair) obs.obs = std::make_unique<PhotometricConv>(ctx_, PhotometricConvShape{n, s, s, w, channels, config.f});
    const size_t spatialOut = static_cast<size_t>(n) * (s - 2) * (s - 2) * w * w * config.f;
    Node& sp = makeNode(obs.output, obs.gradOutput, spatialOut, nullptr);
    if (firstPair) {
      const FusedConv4dShape fs{n, s, s, w, 1, config.f, config.f, true};
      sp.fusedForward = std::make_unique<FusedConv4d>(ctx_, fs);
      if (training) sp.fusedBackward = std::make_unique<FirstConv4dBackward>(ctx_, fs);
      sp.networkInput = cur;
      sp.photometricWeights = obs.weights;
      sp.photometricGradWeights = obs.gradWeights;
    } else {
      SpatialConvShape ss;
      ss.n = n, ss.bh = s, ss.bw = s, ss.w = w, ss.cin = config.f, ss.cout = config.f, ss.relu = true;
      sp.spatial = std::make_unique<SpatialConv>(ctx_, ss);
    }
    cur = sp.output;
    gradCur = sp.gradOutput;
    channels = config.f;
    s -= 2;
  }
  skip[1] = cur;
  gradSkip[1] = gradCur;

  // --- U-Net encoder and bottleneck: level l = 1 .. B, pool then convs
  int size = w;
  auto addConvs = [&](int count, int outChannels) {
    for (int c = 0; c < count; ++c) {
      const LayerSpec& spec = layers_.at(next);
      Conv2dShape cs;
      cs.n = n, cs.h = size, cs.w = size, cs.cin = spec.cin, cs.cout = spec.cout, cs.kernel = 3, cs.relu = true;
      Node& node = makeNode(cur, gradCur, cs.outputCount(), nullptr);
      node.conv = std::make_unique<Conv2d>(ctx_, cs);
      cur = node.output;
      gradCur = node.gradOutput;
    }
    channels = outChannels;
  };
  for (int l = 1; l <= config.levels; ++l) {
    const ImageShape in{n, size, size, channels};
    auto pool = std::make_shared<MaxPool2x2>(ctx_, in);
    size /= 2;
    cl::Buffer& pooled = allocate(pool->outShape().count());
    cl::Buffer* gradPooled = allocateGrad(pool->outShape().count());
    cl::Buffer* poolIn = skip[l];
    cl::Buffer* gradPoolIn = gradSkip[l];
    MaxPool2x2* p = pool.get();
    ops_.push_back(pool);
    steps_.push_back({"pool" + std::to_string(l), [p, poolIn, &pooled] { p->forward(*poolIn, pooled); },
                      [p, poolIn, gradPooled, gradPoolIn] { p->backward(*poolIn, *gradPooled, *gradPoolIn, true); }});
    cur = &pooled;
    gradCur = gradPooled;
    addConvs(config.convsPerLevel, config.f << l);
    if (l < config.levels) {
      skip[l + 1] = cur;
      gradSkip[l + 1] = gradCur;
    }
  }

  // --- decoder: level l = B .. 1: tconv + ReLU, concat with skip l, convs
  for (int l = config.levels; l >= 1; --l) {
    const int outChannels = config.f << (l - 1);
    TransposedConv2dShape ts;
    ts.n = n, ts.h = size, ts.w = size, ts.cin = channels, ts.cout = outChannels, ts.relu = true;
    Node& up = makeNode(cur, gradCur, ts.outputCount(), nullptr);
    up.tconv = std::make_unique<TransposedConv2d>(ctx_, ts);
    size *= 2;
    auto concat = std::make_shared<ChannelConcat>(ctx_, ImageShape{n, size, size, outChannels},
                                                  ImageShape{n, size, size, outChannels});
    cl::Buffer& joined = allocate(concat->outShape().count());
    cl::Buffer* gradJoined = allocateGrad(concat->outShape().count());
    ChannelConcat* c = concat.get();
    ops_.push_back(concat);
    cl::Buffer *a = up.output, *gradA = up.gradOutput, *b = skip[l], *gradB = gradSkip[l];
    steps_.push_back({"concat" + std::to_string(l), [c, a, b, &joined] { c->forward(*a, *b, joined); },
                      // The decoder's use of skip l comes last in the forward pass, so its backward
                      // runs first and overwrites; the pool's backward then accumulates.
                      [c, gradJoined, gradA, gradB] { c->backward(*gradJoined, *gradA, *gradB, false); }});
    cur = &joined;
    gradCur = gradJoined;
    channels = 2 * outChannels;
    addConvs(config.convsPerLevel, outChannels);
  }

  // --- final 1x1 conv f -> 1: the heat-map
  {
    Conv2dShape cs;
    cs.n = n, cs.h = w, cs.w = w, cs.cin = config.f, cs.cout = 1, cs.kernel = 1, cs.relu = false;
    Node& fin = makeNode(cur, gradCur, cs.outputCount(), nullptr);
    fin.conv = std::make_unique<Conv2d>(ctx_, cs);
    heatmap_ = fin.output;
  }
  if (next != layers_.size()) throw clps::Error("UNet4d: internal error, layer table and graph disagree");
}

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

std::vector<float> UNet4d::weights() const {
  return denseFromDevice(weights_.readAll<float>());
}
std::vector<float> UNet4d::gradients() const {
  return denseFromDevice(gradients_.readAll<float>());
}

void UNet4d::forward(const cl::Buffer& input) {
  if (input.bytes() < inputCount() * sizeof(float))
    throw clps::Error("UNet4d::forward: input buffer holds " + std::to_string(input.bytes() / 4) + " floats, need " +
                      std::to_string(inputCount()));
  input_ = input;
  for (size_t i = 0; i < steps_.size(); ++i) runStep(i, true);
}

void UNet4d::setProfiling(bool on) {
  profiling_ = on;
  times_.clear();
  for (const auto& s : steps_) {
    times_.push_back({s.name + " forward", 0});
    times_.push_back({s.name + " backward", 0});
  }
}

void UNet4d::runStep(size_t index, bool forward) {
  const Step& s = steps_[index];
  if (!profiling_) return forward ? s.forward() : s.backward();
  ctx_.finish();
  const auto t0 = std::chrono::steady_clock::now();
  forward ? s.forward() : s.backward();
  ctx_.finish();
  times_[2 * index + (forward ? 0 : 1)].seconds +=
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

const cl::Buffer& UNet4d::heatmap() const { return *heatmap_; }

void UNet4d::backward(const cl::Buffer& gradHeatmap) {
  if (mode_ != Mode::Training) throw clps::Error("UNet4d::backward: the network was built for inference");
  nodes_.back()->gradOutput->copyFrom(gradHeatmap, heatmapCount() * sizeof(float));
  for (size_t i = steps_.size(); i-- > 0;) runStep(i, false);
}

cl::Buffer UNet4d::layerWeights(const std::string& layerName) const {
  for (size_t i = 0; i < layers_.size(); ++i)
    if (layers_[i].name == layerName)
      return weights_.view(deviceOffsets_[i] * sizeof(float), layers_[i].weightCount() * sizeof(float));
  throw clps::Error("UNet4d: no layer named " + layerName);
}

const cl::Buffer& UNet4d::activation(const std::string& layerName) const {
  for (const auto& n : nodes_)
    if (n->spec.name == layerName) {
      if (!n->output)  // the first photometric convolution's, fused away
        throw clps::Error("UNet4d: layer " + layerName + " keeps no activation (the first pair runs fused)");
      return *n->output;
    }
  throw clps::Error("UNet4d: no layer named " + layerName);
}

}  // namespace clps::nn
