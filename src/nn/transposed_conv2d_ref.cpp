// Scalar reference of the transposed convolution (double accumulation), in the scatter form of
// include/clps/nn/transposed_conv2d.hpp; shared by the tests and the benchmark.
#include "clps/nn/transposed_conv2d.hpp"
#include "conv_ref.hpp"

namespace clps::nn::ref {

std::vector<double> conv(ConvPass pass, const TransposedConv2dShape& s, const std::vector<double>& a,
                         const std::vector<double>& b) {
  s.validate();
  const int Ho = 2 * s.h, Wo = 2 * s.w;
  // Every (n, i, j, ky, kx) whose output pixel (2i+ky, 2j+kx) lies inside the 2H x 2W output.
  auto forEachTap = [&](auto f) {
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
  };
  const auto errors = detail::sizeErrors2d("transposed conv2d reference " + s.describe());
  if (pass != ConvPass::BackwardData) return detail::convPass(pass, s, errors, forEachTap, a, b);
  // The data gradient adds each product straight into dx (the other ops sum a tap's first).
  errors.require(a, s.outputCount(), errors.gradOutputName);
  errors.require(b, s.weightCount(), "weights");
  std::vector<double> dx(s.inputCount(), 0.0);
  forEachTap([&](size_t in, size_t out, size_t w) {
    for (int ci = 0; ci < s.cin; ++ci)
      for (int co = 0; co < s.cout; ++co) dx[in + ci] += a[out + co] * b[w + size_t(ci) * s.cout + co];
  });
  return dx;
}

}  // namespace clps::nn::ref
