// ReLU's backward over a flat float buffer (kernels/activation.cl): the convolutions fuse the
// forward ReLU, so the network needs only its gradient.
#pragma once

#include <cstddef>
#include <vector>

#include "clps/runtime/context.hpp"

namespace clps::nn {

class Relu {
 public:
  Relu(cl::Context& ctx, size_t count);
  size_t count() const { return count_; }
  // dx = dy * (y > 0) from the forward OUTPUT y; dx may be dy (in place). Zero at the kink.
  void backward(const cl::Buffer& y, const cl::Buffer& dy, cl::Buffer& dx);

 private:
  cl::Context& ctx_;
  size_t count_;
  cl::Kernel backward_;
};

namespace ref {
std::vector<double> reluForward(const std::vector<double>& x);
std::vector<double> reluBackward(const std::vector<double>& y, const std::vector<double>& dy);
}  // namespace ref

}  // namespace clps::nn
