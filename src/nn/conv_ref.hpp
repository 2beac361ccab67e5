// The one loop nest of the convolutions' scalar references (src/nn/<op>_ref.cpp). Each of them
// sums, over its taps, an input pixel's cin channels times a cin x cout weight matrix into an
// output pixel's cout channels; the ops differ only in which taps there are, so each passes
// its own tap loop and the three passes are written once here.
#pragma once

#include <algorithm>
#include <cstddef>
#include <stdexcept>
#include <string>
#include <vector>

#include "clps/nn/op.hpp"
#include "clps/runtime/error.hpp"

namespace clps::nn::ref::detail {

// How a reference reports an operand of the wrong size: the 2D convolutions' clps::Error
// naming the shape and the counts, the 4D convolutions' std::invalid_argument.
struct SizeErrors {
  std::string reference;  // "conv2d reference <shape>", "spatial conv reference"
  bool invalidArgument = false;
  const char* inputName = "x";  // the names of the input and of the output gradient
  const char* gradOutputName = "dy";
  void require(const std::vector<double>& v, size_t count, const char* what) const {
    if (v.size() == count) return;
    if (invalidArgument) throw std::invalid_argument(reference + ": wrong size of " + what);
    throw clps::Error(reference + ": " + what + " has " + std::to_string(v.size()) + " values, " +
                      std::to_string(count) + " expected");
  }
};
inline SizeErrors sizeErrors2d(std::string reference) {
  return {std::move(reference), false, "input", "gradOutput"};
}
inline SizeErrors sizeErrors4d(std::string reference) {
  return {std::move(reference), true, "x", "dy"};
}

// Pass `pass` of the op of shape s (operands as ref::conv takes them, clps/nn/op.hpp; a tap's
// pixels have s.cin and s.cout channels; s.relu: the forward output goes through ReLU, the
// backward passes take d / d pre-ReLU). forEachTap(f) calls f(input offset, output offset,
// weight-matrix offset) for every tap, in the order the sums run.
template <class Shape, class ForEachTap>
std::vector<double> convPass(ConvPass pass, const Shape& s, const SizeErrors& errors, ForEachTap forEachTap,
                             const std::vector<double>& a, const std::vector<double>& b) {
  const int cin = s.cin, cout = s.cout;
  switch (pass) {
    case ConvPass::Forward: {
      errors.require(a, s.inputCount(), errors.inputName);
      errors.require(b, s.weightCount(), "weights");
      std::vector<double> y(s.outputCount(), 0.0);
      forEachTap([&](size_t in, size_t out, size_t w) {
        for (int ci = 0; ci < cin; ++ci)
          for (int co = 0; co < cout; ++co) y[out + co] += a[in + ci] * b[w + size_t(ci) * cout + co];
      });
      if (s.relu)
        for (double& v : y) v = std::max(v, 0.0);
      return y;
    }
    case ConvPass::BackwardData: {
      errors.require(a, s.outputCount(), errors.gradOutputName);
      errors.require(b, s.weightCount(), "weights");
      std::vector<double> dx(s.inputCount(), 0.0);
      forEachTap([&](size_t in, size_t out, size_t w) {
        for (int ci = 0; ci < cin; ++ci) {
          double acc = 0;
          for (int co = 0; co < cout; ++co) acc += a[out + co] * b[w + size_t(ci) * cout + co];
          dx[in + ci] += acc;
        }
      });
      return dx;
    }
    case ConvPass::BackwardWeights:
      break;
  }
  errors.require(a, s.inputCount(), errors.inputName);
  errors.require(b, s.outputCount(), errors.gradOutputName);
  std::vector<double> dw(s.weightCount(), 0.0);
  forEachTap([&](size_t in, size_t out, size_t w) {
    for (int ci = 0; ci < cin; ++ci)
      for (int co = 0; co < cout; ++co) dw[w + size_t(ci) * cout + co] += a[in + ci] * b[out + co];
  });
  return dw;
}

}  // namespace clps::nn::ref::detail
