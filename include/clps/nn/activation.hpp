// Element-wise ops over flat float buffers: ReLU (kernels/activation.cl) and dst += alpha * src
// (kernels/axpy.cl, for gradients that reach one tensor along two paths).
#pragma once

#include <cstddef>
#include <vector>

#include "clps/runtime/context.hpp"

namespace clps::nn {

class Relu {
 public:
  Relu(cl::Context& ctx, size_t count);
  size_t count() const { return count_; }
  // y = max(x, 0); y may be x (in place).
  void forward(const cl::Buffer& x, cl::Buffer& y);
  // dx = dy * (y > 0) from the forward OUTPUT y; dx may be dy (in place). Zero at the kink.
  void backward(const cl::Buffer& y, const cl::Buffer& dy, cl::Buffer& dx);

 private:
  cl::Context& ctx_;
  size_t count_;
  cl::Kernel forward_, backward_;
};

class Axpy {
 public:
  Axpy(cl::Context& ctx, size_t count);
  // dst += alpha * src over `count` floats; dst must not alias src.
  void run(cl::Buffer& dst, const cl::Buffer& src, float alpha = 1.0f);

 private:
  cl::Context& ctx_;
  size_t count_;
  cl::Kernel kernel_;
};

namespace ref {
std::vector<double> reluForward(const std::vector<double>& x);
std::vector<double> reluBackward(const std::vector<double>& y, const std::vector<double>& dy);
}  // namespace ref

}  // namespace clps::nn
