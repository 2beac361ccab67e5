// Scalar references (double) of the channel concatenation: plain loops, the definitions the device
// kernels are tested against (declared in include/clps/nn/concat.hpp).
#include "clps/nn/concat.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <string>
#include <vector>

#include "clps/runtime/error.hpp"

namespace clps::nn {
namespace ref {

std::vector<double> concatChannels(const std::vector<double>& a, const std::vector<double>& b, const ImageShape& as,
                                   int cb) {
  const size_t pixels = as.pixels(), ca = as.c, cy = ca + cb;
  std::vector<double> y(pixels * cy);
  for (size_t p = 0; p < pixels; ++p) {
    for (size_t k = 0; k < ca; ++k) y[p * cy + k] = a[p * ca + k];
    for (size_t k = 0; k < static_cast<size_t>(cb); ++k) y[p * cy + ca + k] = b[p * cb + k];
  }
  return y;
}

void concatChannelsBackward(const std::vector<double>& dy, const ImageShape& as, int cb, std::vector<double>& da,
                            std::vector<double>& db, bool accumulateSkip) {
  const size_t pixels = as.pixels(), ca = as.c, cy = ca + cb;
  da.assign(pixels * ca, 0.0);
  if (!accumulateSkip) db.assign(pixels * cb, 0.0);
  db.resize(pixels * cb, 0.0);
  for (size_t p = 0; p < pixels; ++p) {
    for (size_t k = 0; k < ca; ++k) da[p * ca + k] = dy[p * cy + k];
    for (size_t k = 0; k < static_cast<size_t>(cb); ++k) db[p * cb + k] += dy[p * cy + ca + k];
  }
}

}  // namespace ref

}  // namespace clps::nn
