// Scalar references (double) of ReLU: plain loops, the definitions the device kernels
// are tested against (declared in include/clps/nn/activation.hpp).
#include "clps/nn/activation.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <string>
#include <vector>

#include "clps/runtime/error.hpp"

namespace clps::nn {
namespace ref {

std::vector<double> reluForward(const std::vector<double>& x) {
  std::vector<double> y(x.size());
  for (size_t i = 0; i < x.size(); ++i) y[i] = x[i] > 0 ? x[i] : 0.0;
  return y;
}

std::vector<double> reluBackward(const std::vector<double>& y, const std::vector<double>& dy) {
  std::vector<double> dx(y.size());
  for (size_t i = 0; i < y.size(); ++i) dx[i] = y[i] > 0 ? dy[i] : 0.0;
  return dx;
}

}  // namespace ref

}  // namespace clps::nn
