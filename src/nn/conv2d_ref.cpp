// Scalar references of the 2D convolution (double accumulation): the obvious loops of the
// formulas in include/clps/nn/conv2d.hpp, shared by the tests and the benchmark.
#include <algorithm>

#include "clps/nn/conv2d.hpp"

namespace clps::nn::ref {
namespace {

void requireSize(const std::vector<double>& v, size_t count, const char* what, const Conv2dShape& s) {
  if (v.size() != count)
    throw Error("conv2d reference " + s.describe() + ": " + what + " has " + std::to_string(v.size()) +
                " values, " + std::to_string(count) + " expected");
}

}  // namespace

std::vector<double> conv2dForward(const Conv2dShape& s, const std::vector<double>& input,
                                  const std::vector<double>& weights) {
  s.validate();
  requireSize(input, s.inputCount(), "input", s);
  requireSize(weights, s.weightCount(), "weights", s);
  const int K = s.kernel, P = K / 2;
  std::vector<double> out(s.outputCount(), 0.0);
  for (int n = 0; n < s.n; ++n)
    for (int y = 0; y < s.h; ++y)
      for (int x = 0; x < s.w; ++x) {
        double* o = &out[((size_t(n) * s.h + y) * s.w + x) * s.cout];
        for (int ky = 0; ky < K; ++ky)
          for (int kx = 0; kx < K; ++kx) {
            const int yy = y + ky - P, xx = x + kx - P;
            if (yy < 0 || yy >= s.h || xx < 0 || xx >= s.w) continue;
            const double* in = &input[((size_t(n) * s.h + yy) * s.w + xx) * s.cin];
            const double* w = &weights[size_t(ky * K + kx) * s.cin * s.cout];
            for (int ci = 0; ci < s.cin; ++ci)
              for (int co = 0; co < s.cout; ++co) o[co] += in[ci] * w[size_t(ci) * s.cout + co];
          }
        if (s.relu)
          for (int co = 0; co < s.cout; ++co) o[co] = std::max(o[co], 0.0);
      }
  return out;
}

std::vector<double> conv2dBackwardData(const Conv2dShape& s, const std::vector<double>& gradOutput,
                                       const std::vector<double>& weights) {
  s.validate();
  requireSize(gradOutput, s.outputCount(), "gradOutput", s);
  requireSize(weights, s.weightCount(), "weights", s);
  const int K = s.kernel, P = K / 2;
  std::vector<double> grad(s.inputCount(), 0.0);
  // Scatter each output gradient back along the forward's index map.
  for (int n = 0; n < s.n; ++n)
    for (int y = 0; y < s.h; ++y)
      for (int x = 0; x < s.w; ++x) {
        const double* g = &gradOutput[((size_t(n) * s.h + y) * s.w + x) * s.cout];
        for (int ky = 0; ky < K; ++ky)
          for (int kx = 0; kx < K; ++kx) {
            const int yy = y + ky - P, xx = x + kx - P;
            if (yy < 0 || yy >= s.h || xx < 0 || xx >= s.w) continue;
            double* d = &grad[((size_t(n) * s.h + yy) * s.w + xx) * s.cin];
            const double* w = &weights[size_t(ky * K + kx) * s.cin * s.cout];
            for (int ci = 0; ci < s.cin; ++ci) {
              double acc = 0;
              for (int co = 0; co < s.cout; ++co) acc += g[co] * w[size_t(ci) * s.cout + co];
              d[ci] += acc;
            }
          }
      }
  return grad;
}

std::vector<double> conv2dBackwardWeights(const Conv2dShape& s, const std::vector<double>& input,
                                          const std::vector<double>& gradOutput) {
  s.validate();
  requireSize(input, s.inputCount(), "input", s);
  requireSize(gradOutput, s.outputCount(), "gradOutput", s);
  const int K = s.kernel, P = K / 2;
  std::vector<double> grad(s.weightCount(), 0.0);
  for (int n = 0; n < s.n; ++n)
    for (int y = 0; y < s.h; ++y)
      for (int x = 0; x < s.w; ++x) {
        const double* g = &gradOutput[((size_t(n) * s.h + y) * s.w + x) * s.cout];
        for (int ky = 0; ky < K; ++ky)
          for (int kx = 0; kx < K; ++kx) {
            const int yy = y + ky - P, xx = x + kx - P;
            if (yy < 0 || yy >= s.h || xx < 0 || xx >= s.w) continue;
            const double* in = &input[((size_t(n) * s.h + yy) * s.w + xx) * s.cin];
            double* d = &grad[size_t(ky * K + kx) * s.cin * s.cout];
            for (int ci = 0; ci < s.cin; ++ci)
              for (int co = 0; co < s.cout; ++co) d[size_t(ci) * s.cout + co] += in[ci] * g[co];
          }
      }
  return grad;
}

}  // namespace clps::nn::ref
