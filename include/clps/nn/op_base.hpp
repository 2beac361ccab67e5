// The bases of the op classes (the convention of clps/nn/op.hpp). OpOn<Shape>: what every op
// built once for a shape keeps, its context and that shape. ConvOp<Shape>: the three passes of a
// convolution (Conv2d, TransposedConv2d, PhotometricConv, SpatialConv), which an op implements
// as one run(pass, ...), as its reference is one ref::conv(pass, ...).
#pragma once

#include <string>

#include "clps/nn/op.hpp"
#include "clps/runtime/context.hpp"

namespace clps::nn {

template <class ShapeT>
class OpOn {
 public:
  using Shape = ShapeT;
  const Shape& shape() const { return shape_; }

 protected:
  OpOn(cl::Context& ctx, const Shape& shape) : ctx_(ctx), shape_(shape) {}
  ~OpOn() = default;
  cl::Context& ctx_;
  Shape shape_;
};

// Each pass is enqueued, overwrites its output and runs at batch n (kBuiltBatch: the built one).
template <class ShapeT>
class ConvOp : public OpOn<ShapeT> {
 public:
  virtual ~ConvOp() = default;
  // y = [relu](conv(x, weights)).
  void forward(const cl::Buffer& x, const cl::Buffer& weights, cl::Buffer& y, int n = kBuiltBatch) {
    run(ConvPass::Forward, x, weights, y, n);
  }
  // dx = the gradient w.r.t. x given dy, the gradient w.r.t. the (pre-ReLU) output.
  void backwardData(const cl::Buffer& dy, const cl::Buffer& weights, cl::Buffer& dx, int n = kBuiltBatch) {
    run(ConvPass::BackwardData, dy, weights, dx, n);
  }
  // dweights = the gradient w.r.t. the weights given the forward input x and dy.
  void backwardWeights(const cl::Buffer& x, const cl::Buffer& dy, cl::Buffer& dweights, int n = kBuiltBatch) {
    run(ConvPass::BackwardWeights, x, dy, dweights, n);
  }
  // Any pass by its name (what the op cases iterate over): its two operands in the order of the
  // pass above, into out at batch n. Each op implements its passes here.
  virtual void run(ConvPass pass, const cl::Buffer& a, const cl::Buffer& b, cl::Buffer& out, int n) = 0;
  // The -D options a pass's kernels were built with, for benchmark records ("": not recorded).
  virtual std::string options(ConvPass) const { return {}; }

 protected:
  using OpOn<ShapeT>::OpOn;
};

}  // namespace clps::nn
