// Scalar reference of the spatial convolution: obvious loops, double accumulation.
#include "clps/nn/spatial_conv.hpp"
#include "conv_ref.hpp"

namespace clps::nn::ref {

std::vector<double> conv(ConvPass pass, const SpatialConvShape& s, const std::vector<double>& a,
                         const std::vector<double>& b) {
  // Offset of [n][i][j][cell][0] in a tensor of spatial extent h x wd with `ch` channels.
  auto at = [&](int n, int i, int j, int h, int wd, size_t cell, int ch) {
    return ((((static_cast<size_t>(n) * h + i) * wd + j) * s.cells()) + cell) * ch;
  };
  // Every (n, i, j, cell, ki, kj): output position (i, j) reads input position (i + ki, j + kj)
  // ('valid' convolution, bh x bw -> oh x ow).
  auto forEachTap = [&](auto f) {
    for (int n = 0; n < s.n; ++n)
      for (int i = 0; i < s.oh(); ++i)
        for (int j = 0; j < s.ow(); ++j)
          for (size_t cell = 0; cell < s.cells(); ++cell)
            for (int ki = 0; ki < 3; ++ki)
              for (int kj = 0; kj < 3; ++kj)
                f(at(n, i + ki, j + kj, s.bh, s.bw, cell, s.cin), at(n, i, j, s.oh(), s.ow(), cell, s.cout),
                  size_t(ki * 3 + kj) * s.cin * s.cout);
  };
  return detail::convPass(pass, s, detail::sizeErrors4d("spatial conv reference"), forEachTap, a, b);
}

}  // namespace clps::nn::ref
