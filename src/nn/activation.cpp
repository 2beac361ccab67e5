#include "clps/nn/activation.hpp"

#include "nn/ops_common.hpp"

namespace clps::nn {
namespace {
size_t groupsOf16(size_t count) { return (count + 15) / 16; }
}  // namespace

Relu::Relu(cl::Context& ctx, size_t count)
    : ctx_(ctx), count_(count), forward_(ctx.kernel("activation", "relu_forward")),
      backward_(ctx.kernel("activation", "relu_backward")) {
  if (count == 0) throw clps::Error("relu: zero elements");
  detail::checkedInt(count, "relu");
}

void Relu::forward(const cl::Buffer& x, cl::Buffer& y) {
  detail::requireBytes(x, count_ * 4, "relu forward", "x");
  detail::requireBytes(y, count_ * 4, "relu forward", "y");
  forward_.setArgs(x, y, static_cast<int>(count_));
  cl::launch(ctx_, forward_, groupsOf16(count_), detail::elementwiseLocal(ctx_));
}

void Relu::backward(const cl::Buffer& y, const cl::Buffer& dy, cl::Buffer& dx) {
  detail::requireBytes(y, count_ * 4, "relu backward", "y");
  detail::requireBytes(dy, count_ * 4, "relu backward", "dy");
  detail::requireBytes(dx, count_ * 4, "relu backward", "dx");
  backward_.setArgs(y, dy, dx, static_cast<int>(count_));
  cl::launch(ctx_, backward_, groupsOf16(count_), detail::elementwiseLocal(ctx_));
}

Axpy::Axpy(cl::Context& ctx, size_t count) : ctx_(ctx), count_(count), kernel_(ctx.kernel("axpy", "axpy")) {
  if (count == 0) throw clps::Error("axpy: zero elements");
  detail::checkedInt(count, "axpy");
}

void Axpy::run(cl::Buffer& dst, const cl::Buffer& src, float alpha) {
  detail::requireBytes(dst, count_ * 4, "axpy", "dst");
  detail::requireBytes(src, count_ * 4, "axpy", "src");
  kernel_.setArgs(dst, src, alpha, static_cast<int>(count_));
  cl::launch(ctx_, kernel_, groupsOf16(count_), detail::elementwiseLocal(ctx_));
}

}  // namespace clps::nn
