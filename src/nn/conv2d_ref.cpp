// Scalar reference of the 2D convolution (double accumulation): the obvious loops of the
// formulas in include/clps/nn/conv2d.hpp, shared by the tests and the benchmark.
#include "clps/nn/conv2d.hpp"
#include "conv_ref.hpp"

namespace clps::nn::ref {

std::vector<double> conv(ConvPass pass, const Conv2dShape& s, const std::vector<double>& a,
                         const std::vector<double>& b) {
  s.validate();
  const int K = s.kernel, P = K / 2;
  // Every (n, y, x, ky, kx) whose input pixel (y + ky - P, x + kx - P) lies inside the image
  // ('same' zero padding).
  auto forEachTap = [&](auto f) {
    for (int n = 0; n < s.n; ++n)
      for (int y = 0; y < s.h; ++y)
        for (int x = 0; x < s.w; ++x)
          for (int ky = 0; ky < K; ++ky)
            for (int kx = 0; kx < K; ++kx) {
              const int yy = y + ky - P, xx = x + kx - P;
              if (yy < 0 || yy >= s.h || xx < 0 || xx >= s.w) continue;
              f(((size_t(n) * s.h + yy) * s.w + xx) * s.cin, ((size_t(n) * s.h + y) * s.w + x) * s.cout,
                size_t(ky * K + kx) * s.cin * s.cout);
            }
  };
  return detail::convPass(pass, s, detail::sizeErrors2d("conv2d reference " + s.describe()), forEachTap, a, b);
}

}  // namespace clps::nn::ref
