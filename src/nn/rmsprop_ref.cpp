// Scalar references (double) of tf.keras RMSprop: plain loops, the definitions the device kernels
// are tested against (declared in include/clps/nn/rmsprop.hpp).
#include "clps/nn/rmsprop.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <string>
#include <vector>

#include "clps/runtime/error.hpp"

namespace clps::nn {
namespace ref {

void rmsPropStep(std::vector<double>& params, const std::vector<double>& grads, std::vector<double>& ms,
                 double learningRate, double rho, double epsilon) {
  for (size_t i = 0; i < params.size(); ++i) {
    ms[i] = rho * ms[i] + (1 - rho) * grads[i] * grads[i];
    params[i] -= learningRate * grads[i] / (std::sqrt(ms[i]) + epsilon);
  }
}

}  // namespace ref

}  // namespace clps::nn
