#include "clps/nn/training_step.hpp"

namespace clps::nn {

TrainingStep::TrainingStep(cl::Context& ctx, const ModelConfig& config, int batch)
    : net_(ctx, config, batch),
      loss_(ctx, batch, config.w),
      optimiser_(ctx, net_.deviceParameterCount()),
      gradHeatmap_(ctx, net_.heatmapCount() * sizeof(float)) {}

void TrainingStep::run(const cl::Buffer& input, const cl::Buffer& normals, float learningRate) {
  computeGradients(input, normals);
  applyGradients(learningRate);
}

void TrainingStep::computeGradients(const cl::Buffer& input, const cl::Buffer& normals) {
  net_.forward(input);
  loss_.forwardBackward(net_.heatmap(), normals, gradHeatmap_);
  net_.backward(gradHeatmap_);
}

void TrainingStep::applyGradients(float learningRate) {
  optimiser_.step(net_.deviceWeights(), net_.deviceGradients(), learningRate);
}

}  // namespace clps::nn
