// Scalar references of the photometric convolution: obvious loops, double accumulation.
#include <stdexcept>

#include "clps/nn/photometric_conv.hpp"

namespace clps::nn::ref {
namespace {
void checkSize(const std::vector<double>& v, size_t n, const char* what) {
  if (v.size() != n) throw std::invalid_argument(std::string("photometric conv reference: wrong size of ") + what);
}
}  // namespace

std::vector<double> photometricConvForward(const PhotometricConvShape& s, const std::vector<double>& x,
                                           const std::vector<double>& weights) {
  checkSize(x, s.inputCount(), "x");
  checkSize(weights, s.weightCount(), "weights");
  const int w = s.w;
  std::vector<double> y(s.outputCount(), 0.0);
  for (size_t m = 0; m < s.maps(); ++m)
    for (int v = 0; v < w; ++v)
      for (int u = 0; u < w; ++u)
        for (int co = 0; co < s.cout; ++co) {
          double acc = 0;
          for (int kv = 0; kv < 3; ++kv)
            for (int ku = 0; ku < 3; ++ku) {
              const int vv = v + kv - 1, uu = u + ku - 1;
              if (vv < 0 || vv >= w || uu < 0 || uu >= w) continue;
              for (int ci = 0; ci < s.cin; ++ci)
                acc += x[((m * w + vv) * w + uu) * s.cin + ci] * weights[((kv * 3 + ku) * s.cin + ci) * s.cout + co];
            }
          y[((m * w + v) * w + u) * s.cout + co] = acc;
        }
  return y;
}

std::vector<double> photometricConvBackwardData(const PhotometricConvShape& s, const std::vector<double>& dy,
                                                const std::vector<double>& weights) {
  checkSize(dy, s.outputCount(), "dy");
  checkSize(weights, s.weightCount(), "weights");
  const int w = s.w;
  std::vector<double> dx(s.inputCount(), 0.0);
  // Scatter form of the forward loops: dx[v+kv-1][u+ku-1][ci] += dy[v][u][co] * w[kv][ku][ci][co].
  for (size_t m = 0; m < s.maps(); ++m)
    for (int v = 0; v < w; ++v)
      for (int u = 0; u < w; ++u)
        for (int kv = 0; kv < 3; ++kv)
          for (int ku = 0; ku < 3; ++ku) {
            const int vv = v + kv - 1, uu = u + ku - 1;
            if (vv < 0 || vv >= w || uu < 0 || uu >= w) continue;
            for (int ci = 0; ci < s.cin; ++ci) {
              double acc = 0;
              for (int co = 0; co < s.cout; ++co)
                acc += dy[((m * w + v) * w + u) * s.cout + co] * weights[((kv * 3 + ku) * s.cin + ci) * s.cout + co];
              dx[((m * w + vv) * w + uu) * s.cin + ci] += acc;
            }
          }
  return dx;
}

std::vector<double> photometricConvBackwardWeights(const PhotometricConvShape& s, const std::vector<double>& x,
                                                   const std::vector<double>& dy) {
  checkSize(x, s.inputCount(), "x");
  checkSize(dy, s.outputCount(), "dy");
  const int w = s.w;
  std::vector<double> dw(s.weightCount(), 0.0);
  for (size_t m = 0; m < s.maps(); ++m)
    for (int v = 0; v < w; ++v)
      for (int u = 0; u < w; ++u)
        for (int kv = 0; kv < 3; ++kv)
          for (int ku = 0; ku < 3; ++ku) {
            const int vv = v + kv - 1, uu = u + ku - 1;
            if (vv < 0 || vv >= w || uu < 0 || uu >= w) continue;
            for (int ci = 0; ci < s.cin; ++ci) {
              const double xv = x[((m * w + vv) * w + uu) * s.cin + ci];
              for (int co = 0; co < s.cout; ++co)
                dw[((kv * 3 + ku) * s.cin + ci) * s.cout + co] += xv * dy[((m * w + v) * w + u) * s.cout + co];
            }
          }
  return dw;
}

}  // namespace clps::nn::ref
