// Scalar references of the spatial convolution: obvious loops, double accumulation.
#include <algorithm>
#include <stdexcept>

#include "clps/nn/spatial_conv.hpp"

namespace clps::nn::ref {
namespace {
void checkSize(const std::vector<double>& v, size_t n, const char* what) {
  if (v.size() != n) throw std::invalid_argument(std::string("spatial conv reference: wrong size of ") + what);
}
// Index of [n][i][j][cell][c] in a tensor of spatial extent h x wd with `ch` channels.
size_t at(const SpatialConvShape& s, int n, int i, int j, int h, int wd, size_t cell, int c, int ch) {
  return ((((static_cast<size_t>(n) * h + i) * wd + j) * s.cells()) + cell) * ch + c;
}
}  // namespace

std::vector<double> spatialConvForward(const SpatialConvShape& s, const std::vector<double>& x,
                                       const std::vector<double>& weights) {
  checkSize(x, s.inputCount(), "x");
  checkSize(weights, s.weightCount(), "weights");
  std::vector<double> y(s.outputCount(), 0.0);
  for (int n = 0; n < s.n; ++n)
    for (int i = 0; i < s.oh(); ++i)
      for (int j = 0; j < s.ow(); ++j)
        for (size_t cell = 0; cell < s.cells(); ++cell)
          for (int co = 0; co < s.cout; ++co) {
            double acc = 0;
            for (int ki = 0; ki < 3; ++ki)
              for (int kj = 0; kj < 3; ++kj)
                for (int ci = 0; ci < s.cin; ++ci)
                  acc += x[at(s, n, i + ki, j + kj, s.bh, s.bw, cell, ci, s.cin)] *
                         weights[((ki * 3 + kj) * s.cin + ci) * s.cout + co];
            y[at(s, n, i, j, s.oh(), s.ow(), cell, co, s.cout)] = s.relu ? std::max(acc, 0.0) : acc;
          }
  return y;
}

std::vector<double> spatialConvBackwardData(const SpatialConvShape& s, const std::vector<double>& dy,
                                            const std::vector<double>& weights) {
  checkSize(dy, s.outputCount(), "dy");
  checkSize(weights, s.weightCount(), "weights");
  std::vector<double> dx(s.inputCount(), 0.0);
  for (int n = 0; n < s.n; ++n)
    for (int i = 0; i < s.oh(); ++i)
      for (int j = 0; j < s.ow(); ++j)
        for (size_t cell = 0; cell < s.cells(); ++cell)
          for (int ki = 0; ki < 3; ++ki)
            for (int kj = 0; kj < 3; ++kj)
              for (int ci = 0; ci < s.cin; ++ci) {
                double acc = 0;
                for (int co = 0; co < s.cout; ++co)
                  acc += dy[at(s, n, i, j, s.oh(), s.ow(), cell, co, s.cout)] *
                         weights[((ki * 3 + kj) * s.cin + ci) * s.cout + co];
                dx[at(s, n, i + ki, j + kj, s.bh, s.bw, cell, ci, s.cin)] += acc;
              }
  return dx;
}

std::vector<double> spatialConvBackwardWeights(const SpatialConvShape& s, const std::vector<double>& x,
                                               const std::vector<double>& dy) {
  checkSize(x, s.inputCount(), "x");
  checkSize(dy, s.outputCount(), "dy");
  std::vector<double> dw(s.weightCount(), 0.0);
  for (int n = 0; n < s.n; ++n)
    for (int i = 0; i < s.oh(); ++i)
      for (int j = 0; j < s.ow(); ++j)
        for (size_t cell = 0; cell < s.cells(); ++cell)
          for (int ki = 0; ki < 3; ++ki)
            for (int kj = 0; kj < 3; ++kj)
              for (int ci = 0; ci < s.cin; ++ci) {
                const double xv = x[at(s, n, i + ki, j + kj, s.bh, s.bw, cell, ci, s.cin)];
                for (int co = 0; co < s.cout; ++co)
                  dw[((ki * 3 + kj) * s.cin + ci) * s.cout + co] += xv * dy[at(s, n, i, j, s.oh(), s.ow(), cell, co, s.cout)];
              }
  return dw;
}

}  // namespace clps::nn::ref
