// Max-pool 2x2, stride 2: [N][H][W][C] -> [N][H/2][W/2][C] (kernels/pool.cl).
// Odd H or W: floor(H/2) x floor(W/2) outputs; the last row/column is ignored and gets zero
// gradient. Ties go to the first element in row-major window order ((0,0), (0,1), (1,0), (1,1)),
// in the forward pass (which value is returned is then immaterial) and in the backward pass (which
// element receives the gradient), as in TensorFlow.
#pragma once

#include <vector>

#include "clps/nn/image_shape.hpp"
#include "clps/runtime/context.hpp"

namespace clps::nn {

class MaxPool2x2 {
 public:
  // `in` is the forward input's shape. Throws clps::Error when H or W is below 2.
  MaxPool2x2(cl::Context& ctx, ImageShape in);
  const ImageShape& outShape() const { return out_; }

  // y = maxpool(x). Enqueued on ctx.queue(); returns without waiting.
  void forward(const cl::Buffer& x, cl::Buffer& y);
  // dx = gradient routed from dy to each window's argmax (recomputed from x); with `accumulate`,
  // added to dx instead of overwriting it. dx must not alias x or dy.
  void backward(const cl::Buffer& x, const cl::Buffer& dy, cl::Buffer& dx, bool accumulate);

 private:
  cl::Context& ctx_;
  ImageShape in_, out_;
  cl::Kernel forward_, backward_;
};

namespace ref {
std::vector<double> maxPool2x2Forward(const std::vector<double>& x, const ImageShape& in);
// Overwrites dx (resized to in.count()) unless accumulate, then adds to it.
void maxPool2x2Backward(const std::vector<double>& x, const std::vector<double>& dy, const ImageShape& in,
                        std::vector<double>& dx, bool accumulate);
}  // namespace ref

}  // namespace clps::nn
