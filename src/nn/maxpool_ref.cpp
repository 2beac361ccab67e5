// Scalar references (double) of the 2x2 max-pool: plain loops, the definitions the device kernels
// are tested against (declared in include/clps/nn/maxpool.hpp).
#include "clps/nn/maxpool.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <string>
#include <vector>

#include "clps/runtime/error.hpp"

namespace clps::nn {
namespace ref {

namespace {
// Index (0..3, row-major) of the window element the forward pass picks: first on ties.
int windowArgmax(const std::vector<double>& x, const ImageShape& in, int s, int oy, int ox, int ch) {
  int best = 0;
  double m = x[in.at(s, 2 * oy, 2 * ox, ch)];
  for (int k = 1; k < 4; ++k) {
    const double v = x[in.at(s, 2 * oy + k / 2, 2 * ox + k % 2, ch)];
    if (v > m) m = v, best = k;
  }
  return best;
}
}  // namespace

std::vector<double> maxPool2x2Forward(const std::vector<double>& x, const ImageShape& in) {
  const ImageShape out{in.n, in.h / 2, in.w / 2, in.c};
  std::vector<double> y(out.count());
  for (int s = 0; s < in.n; ++s)
    for (int oy = 0; oy < out.h; ++oy)
      for (int ox = 0; ox < out.w; ++ox)
        for (int ch = 0; ch < in.c; ++ch) {
          const int k = windowArgmax(x, in, s, oy, ox, ch);
          y[out.at(s, oy, ox, ch)] = x[in.at(s, 2 * oy + k / 2, 2 * ox + k % 2, ch)];
        }
  return y;
}

void maxPool2x2Backward(const std::vector<double>& x, const std::vector<double>& dy, const ImageShape& in,
                        std::vector<double>& dx, bool accumulate) {
  const ImageShape out{in.n, in.h / 2, in.w / 2, in.c};
  if (!accumulate) dx.assign(in.count(), 0.0);
  dx.resize(in.count(), 0.0);
  for (int s = 0; s < in.n; ++s)
    for (int oy = 0; oy < out.h; ++oy)
      for (int ox = 0; ox < out.w; ++ox)
        for (int ch = 0; ch < in.c; ++ch) {
          const int k = windowArgmax(x, in, s, oy, ox, ch);
          dx[in.at(s, 2 * oy + k / 2, 2 * ox + k % 2, ch)] += dy[out.at(s, oy, ox, ch)];
        }
}

}  // namespace ref

}  // namespace clps::nn
