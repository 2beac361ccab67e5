#include "clps/nn/concat.hpp"

#include "nn/ops_common.hpp"

namespace clps::nn {

ChannelConcat::ChannelConcat(cl::Context& ctx, ImageShape a, ImageShape b) : ctx_(ctx), a_(a), b_(b) {
  if (a.n != b.n || a.h != b.h || a.w != b.w)
    throw clps::Error("channel concat: shapes " + a.str() + " and " + b.str() + " differ in N, H or W");
  if (a.c < 1 || b.c < 1 || a.pixels() == 0) throw clps::Error("channel concat: empty input " + a.str() + ", " + b.str());
  out_ = {a.n, a.h, a.w, a.c + b.c};
  detail::checkedInt(out_.count(), "channel concat");
  const std::string options = "-DCONCAT_VW=" + std::to_string(channelVectorWidth({a.c, b.c}));
  forward_ = ctx.kernel("concat", "concat_channels_forward", options);
  backward_ = ctx.kernel("concat", "concat_channels_backward", options);
}

void ChannelConcat::forward(const cl::Buffer& a, const cl::Buffer& b, cl::Buffer& y) {
  detail::requireBytes(a, a_.bytes(), "channel concat forward", "a");
  detail::requireBytes(b, b_.bytes(), "channel concat forward", "b");
  detail::requireBytes(y, out_.bytes(), "channel concat forward", "y");
  forward_.setArgs(a, b, y, static_cast<int>(out_.pixels()), a_.c, b_.c);
  cl::launch(ctx_, forward_, out_.pixels(), detail::elementwiseLocal(ctx_));
}

void ChannelConcat::backward(const cl::Buffer& dy, cl::Buffer& da, cl::Buffer& db, bool accumulateSkip) {
  detail::requireBytes(dy, out_.bytes(), "channel concat backward", "dy");
  detail::requireBytes(da, a_.bytes(), "channel concat backward", "da");
  detail::requireBytes(db, b_.bytes(), "channel concat backward", "db");
  backward_.setArgs(dy, da, db, static_cast<int>(out_.pixels()), a_.c, b_.c, accumulateSkip ? 1 : 0);
  cl::launch(ctx_, backward_, out_.pixels(), detail::elementwiseLocal(ctx_));
}

}  // namespace clps::nn
