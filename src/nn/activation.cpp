#include "clps/nn/activation.hpp"

#include "nn/ops_common.hpp"

namespace clps::nn {
namespace {
size_t groupsOf16(size_t count) { return (count + 15) / 16; }
}  // namespace

Relu::Relu(cl::Context& ctx, size_t count)
    : ctx_(ctx), count_(count), backward_(ctx.kernel("activation", "relu_backward")) {
  if (count == 0) throw clps::Error("relu: zero elements");
  detail::checkedInt(count, "relu");
}

void Relu::backward(const cl::Buffer& y, const cl::Buffer& dy, cl::Buffer& dx) {
  detail::requireBytes(y, count_ * 4, "relu backward", "y");
  detail::requireBytes(dy, count_ * 4, "relu backward", "dy");
  detail::requireBytes(dx, count_ * 4, "relu backward", "dx");
  backward_.setArgs(y, dy, dx, static_cast<int>(count_));
  cl::launch(ctx_, backward_, groupsOf16(count_), detail::elementwiseLocal(ctx_));
}

}  // namespace clps::nn
