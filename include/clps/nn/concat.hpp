// Channel concatenation [N][H][W][Ca] + [N][H][W][Cb] -> [N][H][W][Ca+Cb] (kernels/concat.cl):
// the first input's channels (the decoder's upsampled tensor) first, then the second's (the skip).
#pragma once

#include <vector>

#include "clps/nn/image_shape.hpp"
#include "clps/runtime/context.hpp"

namespace clps::nn {

class ChannelConcat {
 public:
  // `a` and `b` must agree in N, H, W (else clps::Error).
  ChannelConcat(cl::Context& ctx, ImageShape a, ImageShape b);
  const ImageShape& outShape() const { return out_; }

  void forward(const cl::Buffer& a, const cl::Buffer& b, cl::Buffer& y);
  // da = dy's first Ca channels (overwritten); db = the last Cb channels, added to db when
  // accumulateSkip, else overwritten.
  void backward(const cl::Buffer& dy, cl::Buffer& da, cl::Buffer& db, bool accumulateSkip);

 private:
  cl::Context& ctx_;
  ImageShape a_, b_, out_;
  cl::Kernel forward_, backward_;
};

namespace ref {
std::vector<double> concatChannels(const std::vector<double>& a, const std::vector<double>& b, const ImageShape& as,
                                   int cb);
// Splits dy into da (overwritten) and db (added to when accumulateSkip); resizes both.
void concatChannelsBackward(const std::vector<double>& dy, const ImageShape& as, int cb, std::vector<double>& da,
                            std::vector<double>& db, bool accumulateSkip);
}  // namespace ref

}  // namespace clps::nn
