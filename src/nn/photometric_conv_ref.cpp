// Scalar references of the photometric convolution: obvious loops, double accumulation. The
// backward passes take dy w.r.t. the pre-ReLU output (as the op does).
#include <stdexcept>

#include "clps/nn/photometric_conv.hpp"

namespace clps::nn::ref {
namespace {
void checkSize(const std::vector<double>& v, size_t n, const char* what) {
  if (v.size() != n) throw std::invalid_argument(std::string("photometric conv reference: wrong size of ") + what);
}
// Index of input channel c (= plane * cin + ci) at cell (v, u) of output map m's stacked input.
size_t inputAt(const PhotometricConvShape& s, size_t m, int v, int u, int c) {
  const size_t plane = m * s.planes + c / s.cin;
  return ((plane * s.w + v) * s.w + u) * s.cin + c % s.cin;
}
}  // namespace

std::vector<double> photometricConvForward(const PhotometricConvShape& s, const std::vector<double>& x,
                                           const std::vector<double>& weights) {
  checkSize(x, s.inputCount(), "x");
  checkSize(weights, s.weightCount(), "weights");
  const int w = s.w, cin = s.stackedCin();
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
              for (int ci = 0; ci < cin; ++ci)
                acc += x[inputAt(s, m, vv, uu, ci)] * weights[((kv * 3 + ku) * cin + ci) * s.cout + co];
            }
          y[((m * w + v) * w + u) * s.cout + co] = s.relu && acc < 0 ? 0.0 : acc;
        }
  return y;
}

std::vector<double> photometricConvBackwardData(const PhotometricConvShape& s, const std::vector<double>& dy,
                                                const std::vector<double>& weights) {
  checkSize(dy, s.outputCount(), "dy");
  checkSize(weights, s.weightCount(), "weights");
  const int w = s.w, cin = s.stackedCin();
  std::vector<double> dx(s.inputCount(), 0.0);
  // Scatter form of the forward loops: dx[v+kv-1][u+ku-1][ci] += dy[v][u][co] * w[kv][ku][ci][co].
  for (size_t m = 0; m < s.maps(); ++m)
    for (int v = 0; v < w; ++v)
      for (int u = 0; u < w; ++u)
        for (int kv = 0; kv < 3; ++kv)
          for (int ku = 0; ku < 3; ++ku) {
            const int vv = v + kv - 1, uu = u + ku - 1;
            if (vv < 0 || vv >= w || uu < 0 || uu >= w) continue;
            for (int ci = 0; ci < cin; ++ci) {
              double acc = 0;
              for (int co = 0; co < s.cout; ++co)
                acc += dy[((m * w + v) * w + u) * s.cout + co] * weights[((kv * 3 + ku) * cin + ci) * s.cout + co];
              dx[inputAt(s, m, vv, uu, ci)] += acc;
            }
          }
  return dx;
}

std::vector<double> photometricConvBackwardWeights(const PhotometricConvShape& s, const std::vector<double>& x,
                                                   const std::vector<double>& dy) {
  checkSize(x, s.inputCount(), "x");
  checkSize(dy, s.outputCount(), "dy");
  const int w = s.w, cin = s.stackedCin();
  std::vector<double> dw(s.weightCount(), 0.0);
  for (size_t m = 0; m < s.maps(); ++m)
    for (int v = 0; v < w; ++v)
      for (int u = 0; u < w; ++u)
        for (int kv = 0; kv < 3; ++kv)
          for (int ku = 0; ku < 3; ++ku) {
            const int vv = v + kv - 1, uu = u + ku - 1;
            if (vv < 0 || vv >= w || uu < 0 || uu >= w) continue;
            for (int ci = 0; ci < cin; ++ci) {
              const double xv = x[inputAt(s, m, vv, uu, ci)];
              for (int co = 0; co < s.cout; ++co)
                dw[((kv * 3 + ku) * cin + ci) * s.cout + co] += xv * dy[((m * w + v) * w + u) * s.cout + co];
            }
          }
  return dw;
}

}  // namespace clps::nn::ref
