// One optimisation step of the network on the device: forward, heat-map loss and its gradient,
// backward, Keras RMSprop. The whole training state (weights, gradients, optimiser state,
// activations) stays on the device; the host only enqueues and, when asked, reads the loss.
#pragma once

#include "clps/nn/heatmap.hpp"
#include "clps/nn/rmsprop.hpp"
#include "clps/nn/unet4d.hpp"

namespace clps::nn {

class TrainingStep {
 public:
  TrainingStep(cl::Context& ctx, const ModelConfig& config, int batch);
  UNet4d& net() { return net_; }
  RmsProp& optimiser() { return optimiser_; }
  // input [batch][b][b][w][w][1], normals [batch][3]. Enqueued; does not block.
  void run(const cl::Buffer& input, const cl::Buffer& normals, float learningRate);
  // run() in its two halves, for data-parallel training (the gradients are summed over ranks in
  // between): forward, loss and backward into net().deviceGradients(); then the RMSprop update.
  void computeGradients(const cl::Buffer& input, const cl::Buffer& normals);
  void applyGradients(float learningRate);
  // The loss of the last run() (blocks until it is known).
  float lastLoss() const { return loss_.readLoss(); }

 private:
  UNet4d net_;
  HeatmapLoss loss_;
  RmsProp optimiser_;
  cl::Buffer gradHeatmap_;
};

}  // namespace clps::nn
