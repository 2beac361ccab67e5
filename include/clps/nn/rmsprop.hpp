// RMSprop with its state on the device, exactly as tf.keras 2.x (the version the authors trained
// with, 2021): keras optimizer_v2/rmsprop.py, RMSprop._resource_apply_dense, the branch taken
// with momentum = 0 and centered = False (the defaults):
//
//   ms    <- rho * ms + (1 - rho) * g^2             ms (the "rms" slot) starts at zero
//   param <- param - lr * g / (sqrt(ms) + epsilon)   epsilon OUTSIDE the square root
//
// rho = 0.9, epsilon = 1e-7. Not to be confused with TensorFlow's ApplyRMSProp kernel (used by
// tf.keras only when momentum > 0) and Keras 3, which put epsilon inside the root; torch.optim's
// RMSprop has this form but other defaults (alpha 0.99, eps 1e-8). One kernel over one
// flat parameter buffer (kernels/rmsprop.cl); the learning rate comes with every call (the
// schedule lives on the host).
#pragma once

#include <cstddef>
#include <vector>

#include "clps/runtime/context.hpp"

namespace clps::nn {

struct RmsPropSettings {
  float rho = 0.9f;
  float epsilon = 1e-7f;
};

class RmsProp {
 public:
  // Allocates the mean-square state (count floats, zeroed).
  RmsProp(cl::Context& ctx, size_t count, RmsPropSettings settings = {});
  size_t count() const { return count_; }
  const RmsPropSettings& settings() const { return settings_; }
  // The optimiser state, for checkpoints: read it, or write a saved one back.
  cl::Buffer& meanSquare() { return ms_; }
  void resetState();  // ms = 0

  // params -= lr * grads / (sqrt(ms) + epsilon), after updating ms. Enqueued, not waited for.
  void step(cl::Buffer& params, const cl::Buffer& grads, float learningRate);

 private:
  cl::Context& ctx_;
  size_t count_;
  RmsPropSettings settings_;
  cl::Buffer ms_;
  cl::Kernel kernel_;
};

namespace ref {
// The same update in double (params and ms updated in place).
void rmsPropStep(std::vector<double>& params, const std::vector<double>& grads, std::vector<double>& ms,
                 double learningRate, double rho = 0.9, double epsilon = 1e-7);
}  // namespace ref

}  // namespace clps::nn
