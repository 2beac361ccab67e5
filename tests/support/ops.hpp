// Helpers shared by the op tests (tests/nn/test_*.cpp): the passes against their references
// (expectMatchesReferences), float/double conversion, device upload, central finite differences
// in double for checking the reference backward passes, and
// bit-for-bit checks against a replayed accumulation order (test_conv2d, test_transposed_conv2d).
#pragma once

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <random>
#include <vector>

#include "clps/nn/op_cases.hpp"
#include "clps/runtime/context.hpp"
#include "support/errors.hpp"
#include "support/harness.hpp"

namespace clps::testing {

// The model's observation-map width, 48; 24 on the simulator (Oclgrind), a quarter of the cells.
inline int modelMapWidth() { return onSimulator() ? 24 : 48; }

inline std::vector<double> toDouble(const std::vector<float>& v) { return {v.begin(), v.end()}; }
inline std::vector<float> toFloat(const std::vector<double>& v) {
  std::vector<float> out(v.size());
  for (size_t i = 0; i < v.size(); ++i) out[i] = static_cast<float>(v[i]);
  return out;
}

inline cl::Buffer upload(cl::Context& ctx, const std::vector<float>& v) {
  cl::Buffer b(ctx, v.size() * sizeof(float));
  b.write(v);
  return b;
}

// Outputs that must equal, bit for bit, a reference replaying the kernel's own accumulation order
// (overlapping tiles must store the same bits): ADD_FAILUREs for the first few elements
// i where got[i] != want(i), and the number of them.
inline size_t bitMismatches(const std::vector<float>& got, const std::function<float(size_t)>& want) {
  size_t mismatches = 0;
  for (size_t i = 0; i < got.size(); ++i) {
    const float w = want(i);
    if (got[i] != w && mismatches++ < 5)
      ADD_FAILURE() << "element " << i << ": " << got[i] << " against " << w << " (another accumulation order)";
  }
  return mismatches;
}

// d f / d x_i by central differences, for every i.
inline std::vector<double> finiteDifferenceGradient(const std::function<double(const std::vector<double>&)>& f,
                                                    std::vector<double> x, double h) {
  std::vector<double> g(x.size());
  for (size_t i = 0; i < x.size(); ++i) {
    const double keep = x[i];
    x[i] = keep + h;
    const double up = f(x);
    x[i] = keep - h;
    const double down = f(x);
    x[i] = keep;
    g[i] = (up - down) / (2 * h);
  }
  return g;
}

inline double dot(const std::vector<double>& a, const std::vector<double>& b) {
  double s = 0;
  for (size_t i = 0; i < a.size(); ++i) s += a[i] * b[i];
  return s;
}

// d L / d v of L(v) = <g, f(v)> by central differences in double: what a linear op's reference
// backward (given the output gradient g) must equal.
inline std::vector<double> finiteDifferenceGradient(const std::function<std::vector<double>(const std::vector<double>&)>& f,
                                                    const std::vector<double>& v, const std::vector<double>& g,
                                                    double h) {
  return finiteDifferenceGradient([&](const std::vector<double>& u) { return dot(g, f(u)); }, v, h);
}

// Fatal failure at the first i where |a[i] - b[i]| > atol + rtol |b[i]| (references against
// finite differences, both in double).
inline void expectAllNear(const std::vector<double>& a, const std::vector<double>& b, double atol, double rtol,
                          const char* what) {
  ASSERT_EQ(a.size(), b.size()) << what;
  for (size_t i = 0; i < a.size(); ++i) ASSERT_NEAR(a[i], b[i], atol + rtol * std::abs(b[i])) << what << " at " << i;
}

// Random operands of a convolution reference (ref::conv, clps/nn/op.hpp): x, the weights w and
// an output gradient g, uniform in [-1, 1], drawn in that order.
struct ConvOperands {
  std::vector<double> x, w, g;
};
template <class Shape>
ConvOperands randomConvOperands(const Shape& s, TestRng& rng) {
  ConvOperands o;
  o.x = toDouble(rng.uniformVector(s.inputCount()));
  o.w = toDouble(rng.uniformVector(s.weightCount()));
  o.g = toDouble(rng.uniformVector(s.outputCount()));
  return o;
}

// A convolution reference's two backward passes against central differences (step h) of
// L = <forward(x, w), g> in double, each element within atol + rtol |difference| (expectAllNear).
template <class Shape>
void expectBackwardMatchesFiniteDifferences(const Shape& s, const ConvOperands& o, double h, double atol, double rtol) {
  using nn::ConvPass;
  const auto forward = [&](const std::vector<double>& x, const std::vector<double>& w) {
    return nn::ref::conv(ConvPass::Forward, s, x, w);
  };
  expectAllNear(nn::ref::conv(ConvPass::BackwardData, s, o.g, o.w),
                finiteDifferenceGradient([&](const std::vector<double>& v) { return forward(v, o.w); }, o.x, o.g, h),
                atol, rtol, "d/dx");
  expectAllNear(nn::ref::conv(ConvPass::BackwardWeights, s, o.x, o.g),
                finiteDifferenceGradient([&](const std::vector<double>& v) { return forward(o.x, v); }, o.w, o.g, h),
                atol, rtol, "d/dw");
}

// A convolution's passes refuse a batch above the built one and buffers too small, naming the
// buffer: forward's output and input ("buffer x"), the data gradient, the weight gradient
// ("dweights").
template <class Shape>
void expectPassBufferErrors(cl::Context& ctx, nn::ConvOp<Shape>& op) {
  const Shape& s = op.shape();
  cl::Buffer x(ctx, s.inputCount() * 4), w(ctx, s.weightCount() * 4), y(ctx, s.outputCount() * 4);
  cl::Buffer small(ctx, 16);
  EXPECT_THROW(op.forward(x, w, y, s.n + 1), clps::Error);  // batch larger than built
  EXPECT_THROW(op.forward(x, w, small), clps::Error);       // output too small
  EXPECT_THROW(op.backwardData(y, w, small), clps::Error);
  expectErrorContaining([&] { op.forward(small, w, y); }, {"buffer x"});
  expectErrorContaining([&] { op.backwardWeights(x, y, small); }, {"dweights"});
}

// Distinct values: a shuffled grid of `n` values spaced `step` apart, never 0. Inputs to max-pool
// and ReLU finite-difference checks, so that no perturbation of size < step/2 crosses a tie or a kink.
inline std::vector<double> distinctValues(size_t n, double step, std::mt19937_64& rng) {
  std::vector<double> v(n);
  for (size_t i = 0; i < n; ++i) v[i] = (static_cast<double>(i) - n / 2.0 + 0.25) * step;
  std::shuffle(v.begin(), v.end(), rng);
  return v;
}

// Every pass of an op case (clps/nn/op_cases.hpp) at batch n against its references, by the
// one checker clps-bench uses too (nn::checkOpCase: outputs within kForwardTol / kBackwardTol,
// canaries after every buffer, outputs starting as a sentinel, inputs untouched), each finding a
// test failure. Draws from `rng` when given, else from a TestRng of the test's name. Returns the
// check, whose outputs hold the references, for checks particular to the op.
inline nn::OpCheck expectMatchesReferences(const nn::OpCase& op, int n, TestRng* rng = nullptr) {
  SCOPED_TRACE(op.family + " " + op.describe + " called with n=" + std::to_string(n));
  TestRng ownRng;
  TestRng& random = rng ? *rng : ownRng;
  const nn::OpCheck check = nn::checkOpCase(testContext(), op, n, random.engine()());
  for (const auto& o : check.outputs) {
    EXPECT_EQ(o.mismatches, 0u) << check.what << " " << o.pass << " " << o.output << ": " << o.firstMismatches;
    EXPECT_TRUE(o.canaryIntact) << check.what << " " << o.pass << " " << o.output << ": written past its end";
  }
  EXPECT_TRUE(check.inputsChanged.empty()) << check.failures();
  return check;
}

}  // namespace clps::testing
