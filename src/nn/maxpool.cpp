#include "clps/nn/maxpool.hpp"

#include "nn/ops_common.hpp"

namespace clps::nn {

MaxPool2x2::MaxPool2x2(cl::Context& ctx, ImageShape in) : ctx_(ctx), in_(in) {
  if (in.n < 1 || in.h < 2 || in.w < 2 || in.c < 1) throw clps::Error("maxpool 2x2: input shape " + in.str() + " too small");
  detail::checkedInt(in.count(), "maxpool 2x2");
  out_ = {in.n, in.h / 2, in.w / 2, in.c};
  const std::string options = "-DPOOL_VW=" + std::to_string(channelVectorWidth({in.c}));
  forward_ = ctx.kernel("pool", "maxpool2x2_forward", options);
  backward_ = ctx.kernel("pool", "maxpool2x2_backward", options);
}

void MaxPool2x2::forward(const cl::Buffer& x, cl::Buffer& y) {
  detail::requireBytes(x, in_.bytes(), "maxpool 2x2 forward", "x");
  detail::requireBytes(y, out_.bytes(), "maxpool 2x2 forward", "y");
  forward_.setArgs(x, y, in_.n, in_.h, in_.w, in_.c);
  cl::launch(ctx_, forward_, out_.pixels(), detail::elementwiseLocal(ctx_));
}

void MaxPool2x2::backward(const cl::Buffer& x, const cl::Buffer& dy, cl::Buffer& dx, bool accumulate) {
  detail::requireBytes(x, in_.bytes(), "maxpool 2x2 backward", "x");
  detail::requireBytes(dy, out_.bytes(), "maxpool 2x2 backward", "dy");
  detail::requireBytes(dx, in_.bytes(), "maxpool 2x2 backward", "dx");
  backward_.setArgs(x, dy, dx, in_.n, in_.h, in_.w, in_.c, accumulate ? 1 : 0);
  const size_t windows = static_cast<size_t>(in_.n) * ((in_.h + 1) / 2) * ((in_.w + 1) / 2);
  cl::launch(ctx_, backward_, windows, detail::elementwiseLocal(ctx_));
}

}  // namespace clps::nn
