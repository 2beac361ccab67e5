// The whole network of docs/method on the device: the separable 4D part, the bias-free U-Net and
// its heat-map output, forward and backward, for one batch size fixed at construction.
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

class UNet4d {
 public:
  enum class Mode {
    Training,   // input: patches [batch][b][b][w][w][1]; forward and backward
    Inference,  // input: patches; forward only (no gradient buffers: half the memory)
    // input: the 4D part's output [batch][w][w][f], computed elsewhere (fully-convolutional image
    // inference, nn/image_inference.hpp); forward only; the 4D layers' weights still live here.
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

  // Per-step wall times (seconds, summed since the last reset) when profiling is on: every op
  // then waits for its own completion, so the total is slower than an unprofiled run.
  void setProfiling(bool on);
  struct StepTime {
    std::string name;  // "enc1_conv1 forward", "pool2 backward", ...
    double seconds = 0;
  };
  const std::vector<StepTime>& stepTimes() const { return times_; }

  // The device weights of one layer (a view into deviceWeights()).
  cl::Buffer layerWeights(const std::string& layerName) const;

  // Forward activation by layer name (the layer's output after its ReLU), for tests and debugging;
  // throws for conv1_obs (the first pair runs fused in every mode, that output never exists).
  const cl::Buffer& activation(const std::string& layerName) const;

 private:
  struct Node;
  struct Step {
    std::string name;
    std::function<void()> forward, backward;
  };
  void runStep(size_t index, bool forward);
  bool profiling_ = false;
  std::vector<StepTime> times_;  // 2 per step: forward then backward
  cl::Context& ctx_;
  ModelConfig config_;
  int batch_;
  Mode mode_;
  std::vector<LayerSpec> layers_;
  std::vector<size_t> deviceOffsets_;  // per layer, in floats
  size_t deviceCount_ = 0;
  cl::Buffer weights_, gradients_;
  cl::Buffer input_;  // the buffer of the current forward() (a retained handle, not a copy)
  std::vector<std::unique_ptr<Node>> nodes_;
  std::vector<std::shared_ptr<void>> ops_;  // pools, concatenations: owned here, used by steps_
  std::vector<std::unique_ptr<cl::Buffer>> buffers_;
  std::vector<Step> steps_;
  const cl::Buffer* heatmap_ = nullptr;
  cl::Buffer& allocate(size_t floats);
};

}  // namespace clps::nn
