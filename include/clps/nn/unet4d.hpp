// The network of docs/method.md on the device, forward and backward, for one batch size fixed at
// construction: the separable 4D front (Front4d), the bias-free U-Net and its heat-map output.
// src/nn/unet4d.cpp lists the layers in order: Front4d::forward and backward, then
// UNet4d::forward and backward; the constructors build what they run, once.
//
// All weights live in one flat device buffer (and their gradients in another), each layer at an
// offset aligned for sub-buffer views, so the optimiser updates every parameter with one kernel.
// On the host, weights are exchanged in the dense order of ModelConfig::layers() (weightOffset),
// the order of the weights file. Activations and gradients are allocated once, here.
#pragma once

#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "clps/nn/model_config.hpp"
#include "clps/runtime/context.hpp"

namespace clps::nn {

class Conv2d;

// One layer's weights and weight gradients: views into a network's flat buffers.
struct LayerParams {
  cl::Buffer weights, gradients;
};
using LayerParamsOf = std::function<LayerParams(const std::string& layerName)>;

// Wall time per named step, summed since the last reset, when on; each timed step then waits for
// the queue before and after, so a profiled pass is slower than an unprofiled one. Off, run()
// only calls the step.
class StepTimer {
 public:
  struct StepTime {
    std::string name;  // "enc1_conv1 forward", "pool2 backward", ...
    double seconds = 0;
  };
  explicit StepTimer(cl::Context& ctx) : ctx_(ctx) {}
  void reset(bool on) {
    on_ = on;
    times_.clear();
  }
  template <class Step>
  void run(const std::string& name, const char* pass, Step&& step) {
    if (!on_) return step();
    timed(*pass ? name + " " + pass : name, step);
  }
  const std::vector<StepTime>& times() const { return times_; }

 private:
  void timed(const std::string& name, const std::function<void()>& step);
  cl::Context& ctx_;
  bool on_ = false;
  std::vector<StepTime> times_;  // in the order the steps first ran
};

// The separable 4D front (docs/method.md, network step 1): (b-1)/2 pairs conv{k}_obs (3x3 'same'
// over the map axes) and conv{k}_spatial (3x3 'valid' over the neighbourhood axes, ReLU), each
// pair shrinking the neighbourhood grid by 2:
//   x [n][side][side][w][w][1] -> y [n][side-b+1][side-b+1][w][w][f]
// side = b: one sample per patch (UNet4d; y is skip 1); side = T + b - 1: a T x T tile of pixels
// evaluated fully-convolutionally (UNet4dEstimator), neighbours sharing the work.
// The fused forms are chosen here, once: the first pair (one input channel) runs as one
// FusedConv4d forward and, in training, one FirstConv4dBackward; a later pair at one output
// position (side 3: the last pair with side = b) as one CombinedConv4d each way. Their
// intermediates and those intermediates' gradients never reach memory. Later pairs on a tile run
// as their two ops (fewer multiply-adds there: docs/kernels.md).
class Front4d {
 public:
  // `params` gives each front layer's weights (and, when training, gradients) by name.
  Front4d(cl::Context& ctx, const ModelConfig& config, int batch, int side, bool training,
          const LayerParamsOf& params);
  ~Front4d();
  Front4d(const Front4d&) = delete;
  Front4d& operator=(const Front4d&) = delete;

  // The form a pair runs in at neighbourhood side `side` (its photometric layer conv{k}_obs): the
  // first pair fused (FusedConv4d, FirstConv4dBackward), a later one at one output position
  // combined (CombinedConv4d), the others as their two ops.
  enum class PairForm { Fused, Combined, TwoOps };
  static PairForm pairForm(const LayerSpec& photometric, int side);

  size_t inputCount() const;   // batch * side * side * w * w
  size_t outputCount() const;  // batch * (side-b+1)^2 * w * w * f
  void forward(const cl::Buffer& x, StepTimer* timer = nullptr);
  // Every front weight gradient from gradOutput() (d loss / d output(), turned in place into the
  // gradient w.r.t. the last ReLU's input); x is the last forward's. Training only.
  void backward(const cl::Buffer& x, StepTimer* timer = nullptr);
  const cl::Buffer& output() const;
  cl::Buffer& gradOutput();
  // A front layer's output (conv{k}_spatial: after its ReLU); null when `layerName` is no front
  // layer; throws for the conv{k}_obs of a pair that runs as one op (fused or combined), whose
  // output never exists.
  const cl::Buffer* activation(const std::string& layerName) const;

 private:
  struct Pair;
  std::vector<std::unique_ptr<Pair>> pairs_;
  size_t inputCount_ = 0;
  StepTimer idle_;  // when the caller times nothing
};

class UNet4d {
 public:
  enum class Mode {
    Training,   // input: patches [batch][b][b][w][w][1]; forward and backward
    Inference,  // input: patches; forward only (no gradient buffers: half the memory)
    // input: the 4D front's output [batch][w][w][f], computed by a Front4d elsewhere (the
    // fully-convolutional path of UNet4dEstimator, on this network's layerParams()); forward only.
    FeaturesInference,
  };
  UNet4d(cl::Context& ctx, const ModelConfig& config, int batch, Mode mode = Mode::Training);
  ~UNet4d();
  UNet4d(const UNet4d&) = delete;
  UNet4d& operator=(const UNet4d&) = delete;

  const ModelConfig& config() const { return config_; }
  int batch() const { return batch_; }
  Mode mode() const { return mode_; }
  size_t inputCount() const;    // batch * b * b * w * w (FeaturesInference: batch * w * w * f)
  size_t heatmapCount() const;  // batch * w * w

  // Dense host order (ModelConfig::layers()); sizes are checked.
  void setWeights(const std::vector<float>& dense);
  std::vector<float> weights() const;
  std::vector<float> gradients() const;
  // Conversions between the dense host order and the aligned device layout of the flat buffers
  // (e.g. for the optimiser's state, which has the device layout).
  std::vector<float> denseFromDevice(const std::vector<float>& deviceLayout) const;
  std::vector<float> deviceFromDense(const std::vector<float>& dense) const;
  // The flat device buffers (aligned layout; padding holds zeros) for the optimiser.
  cl::Buffer& deviceWeights() { return weights_; }
  cl::Buffer& deviceGradients() { return gradients_; }
  size_t deviceParameterCount() const { return deviceCount_; }

  // input [batch][b][b][w][w][1] -> heatmap() [batch][w][w]. Enqueued; does not block.
  void forward(const cl::Buffer& input);
  const cl::Buffer& heatmap() const;
  // From d loss / d heatmap [batch][w][w]: every weight gradient into deviceGradients()
  // (overwritten). Needs the activations of the last forward().
  void backward(const cl::Buffer& gradHeatmap);

  // Per-step wall times (seconds, summed since the last reset) when profiling is on (StepTimer).
  using StepTime = StepTimer::StepTime;
  void setProfiling(bool on) { timer_.reset(on); }
  const std::vector<StepTime>& stepTimes() const { return timer_.times(); }

  // One layer's views into deviceWeights() and deviceGradients(); layerParams() binds them by name
  // (for a Front4d built on these weights).
  LayerParams params(const std::string& layerName) const;
  LayerParamsOf layerParams() const;

  // Forward activation by layer name (the layer's output after its ReLU), for tests and debugging;
  // throws for conv{k}_obs of the pairs that run as one op (with side = b: every pair's but the
  // tile pairs', docs/kernels.md), whose output never exists.
  const cl::Buffer& activation(const std::string& layerName) const;

 private:
  template <class Op>
  struct Layer;
  struct EncoderLevel;
  struct DecoderLevel;
  struct Activation;
  struct Builder;
  // The constructor's steps, in forward order (src/nn/unet4d.cpp).
  void allocateParameters();
  Activation buildFront(Builder& b);
  Activation buildEncoder(Builder& b, Activation skip);
  Activation buildDecoder(Builder& b, Activation bottleneck);
  cl::Context& ctx_;
  ModelConfig config_;
  int batch_;
  Mode mode_;
  std::vector<LayerSpec> layers_;
  std::vector<size_t> deviceOffsets_;  // per layer, in floats
  size_t deviceCount_ = 0;
  cl::Buffer weights_, gradients_;
  cl::Buffer input_;  // the buffer of the current forward() (a retained handle, not a copy)
  StepTimer timer_;
  std::unique_ptr<Front4d> front_;  // null in FeaturesInference
  std::vector<std::unique_ptr<EncoderLevel>> encoder_;  // levels 1 .. B (B: the bottleneck)
  std::vector<std::unique_ptr<DecoderLevel>> decoder_;  // levels B .. 1
  std::unique_ptr<Layer<Conv2d>> final_;  // final_1x1: the heat-map
};

}  // namespace clps::nn
