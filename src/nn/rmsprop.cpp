#include "clps/nn/rmsprop.hpp"

#include <cmath>

#include "nn/ops_common.hpp"

namespace clps::nn {

RmsProp::RmsProp(cl::Context& ctx, size_t count, RmsPropSettings settings)
    : ctx_(ctx), count_(count), settings_(settings), ms_(ctx, count * sizeof(float)),
      kernel_(ctx.kernel("rmsprop", "rmsprop_update")) {
  detail::checkedInt(count, "rmsprop");
  resetState();
}

void RmsProp::resetState() { ms_.fillZero(); }

void RmsProp::step(cl::Buffer& params, const cl::Buffer& grads, float learningRate) {
  detail::requireBytes(params, count_ * 4, "rmsprop", "params");
  detail::requireBytes(grads, count_ * 4, "rmsprop", "grads");
  kernel_.setArgs(params, grads, ms_, learningRate, settings_.rho, settings_.epsilon, static_cast<int>(count_));
  cl::launch(ctx_, kernel_, (count_ + 15) / 16, detail::elementwiseLocal(ctx_));
}

}  // namespace clps::nn
