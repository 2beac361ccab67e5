// Scalar references of the transposed convolution (double accumulation), in the scatter form of
// include/clps/nn/transposed_conv2d.hpp; shared by the tests and the benchmark.
#include <algorithm>

#include "clps/nn/transposed_conv2d.hpp"

namespace clps::nn::ref {
namespace {

void requireSize(const std::vector<double>& v, size_t count, const char* what, const TransposedConv2dShape& s) {
  if (v.size() != count)
    throw Error("transposed conv2d reference " + s.describe() + ": " + what + " has " + std::to_string(v.size()) +
                " values, " + std::to_string(count) + " expected");
}

// Calls f(inputOffset, outputOffset, weightOffset) for every (n, i, j, ky, kx) whose output
// pixel (2i+ky, 2j+kx) lies inside the 2H x 2W output.
template <typename F>
void forEachContribution(const TransposedConv2dShape& s, F f) {
  const int Ho = 2 * s.h, Wo = 2 * s.w;
  for (int n = 0; n < s.n; ++n)
    for (int i = 0; i < s.h; ++i)
      for (int j = 0; j < s.w; ++j)
        for (int ky = 0; ky < 3; ++ky)
          for (int kx = 0; kx < 3; ++kx) {
            const int oy = 2 * i + ky, ox = 2 * j + kx;
            if (oy >= Ho || ox >= Wo) continue;
            f(((size_t(n) * s.h + i) * s.w + j) * s.cin, ((size_t(n) * Ho + oy) * Wo + ox) * s.cout,
              size_t(ky * 3 + kx) * s.cin * s.cout);
          }
}

}  // namespace

std::vector<double> transposedConv2dForward(const TransposedConv2dShape& s, const std::vector<double>& input,
                                            const std::vector<double>& weights) {
  s.validate();
  requireSize(input, s.inputCount(), "input", s);
  requireSize(weights, s.weightCount(), "weights", s);
  std::vector<double> out(s.outputCount(), 0.0);
  forEachContribution(s, [&](size_t in, size_t o, size_t w) {
    for (int ci = 0; ci < s.cin; ++ci)
      for (int co = 0; co < s.cout; ++co) out[o + co] += input[in + ci] * weights[w + size_t(ci) * s.cout + co];
  });
  if (s.relu)
    for (double& v : out) v = std::max(v, 0.0);
  return out;
}

std::vector<double> transposedConv2dBackwardData(const TransposedConv2dShape& s,
                                                 const std::vector<double>& gradOutput,
                                                 const std::vector<double>& weights) {
  s.validate();
  requireSize(gradOutput, s.outputCount(), "gradOutput", s);
  requireSize(weights, s.weightCount(), "weights", s);
  std::vector<double> grad(s.inputCount(), 0.0);
  forEachContribution(s, [&](size_t in, size_t o, size_t w) {
    for (int ci = 0; ci < s.cin; ++ci)
      for (int co = 0; co < s.cout; ++co) grad[in + ci] += gradOutput[o + co] * weights[w + size_t(ci) * s.cout + co];
  });
  return grad;
}

std::vector<double> transposedConv2dBackwardWeights(const TransposedConv2dShape& s,
                                                    const std::vector<double>& input,
                                                    const std::vector<double>& gradOutput) {
  s.validate();
  requireSize(input, s.inputCount(), "input", s);
  requireSize(gradOutput, s.outputCount(), "gradOutput", s);
  std::vector<double> grad(s.weightCount(), 0.0);
  forEachContribution(s, [&](size_t in, size_t o, size_t w) {
    for (int ci = 0; ci < s.cin; ++ci)
      for (int co = 0; co < s.cout; ++co) grad[w + size_t(ci) * s.cout + co] += input[in + ci] * gradOutput[o + co];
  });
  return grad;
}

}  // namespace clps::nn::ref
