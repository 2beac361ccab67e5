// Helpers shared by the op tests (tests/nn/test_*.cpp): float/double conversion, device upload,
// central finite differences in double for checking the reference backward passes, and
// bit-for-bit checks against a replayed accumulation order (test_conv2d, test_transposed_conv2d).
#pragma once

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <random>
#include <vector>

#include "clps/runtime/context.hpp"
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

// Distinct values: a shuffled grid of `n` values spaced `step` apart, never 0. Inputs to max-pool
// and ReLU finite-difference checks, so that no perturbation of size < step/2 crosses a tie or a kink.
inline std::vector<double> distinctValues(size_t n, double step, std::mt19937_64& rng) {
  std::vector<double> v(n);
  for (size_t i = 0; i < n; ++i) v[i] = (static_cast<double>(i) - n / 2.0 + 0.25) * step;
  std::shuffle(v.begin(), v.end(), rng);
  return v;
}

// The three passes of an op (include/clps/nn/op.hpp) built for `built`, called at batch n <= built.n,
// on random inputs (weights uniform in [-weightScale, weightScale]) against its references
// forward(s, x, w), backwardData(s, dy, w), backwardWeights(s, x, dy) at the call's shape s: the
// passes within kForwardTol / kBackwardTol, no write past any output (canaries), the inputs
// untouched. Outputs start as CanaryBuffer's sentinel: a pass that accumulates instead of
// overwriting, or skips an element, fails. Draws from `rng` when given, else from a TestRng of the
// test's name. Returns the reference forward output, for checks particular to the op.
template <class Op, class Shape, class Forward, class BackwardData, class BackwardWeights>
std::vector<double> checkPassesAgainstReferences(const Shape& built, int n, Forward forward,
                                                 BackwardData backwardData, BackwardWeights backwardWeights,
                                                 float weightScale = 1.f, TestRng* rng = nullptr) {
  auto& ctx = testContext();
  TestRng ownRng;
  TestRng& random = rng ? *rng : ownRng;
  Op op(ctx, built);
  Shape s = built;
  s.n = n;
  const auto x = random.uniformVector(s.inputCount());
  const auto w = random.uniformVector(s.weightCount(), -weightScale, weightScale);
  const auto dy = random.uniformVector(s.outputCount());
  CanaryBuffer bx(ctx, s.inputCount()), bw(ctx, s.weightCount()), bdy(ctx, s.outputCount());
  bx.write(x);
  bw.write(w);
  bdy.write(dy);
  CanaryBuffer by(ctx, s.outputCount()), bdx(ctx, s.inputCount()), bdw(ctx, s.weightCount());
  op.forward(bx, bw, by.buffer(), n);
  op.backwardData(bdy, bw, bdx.buffer(), n);
  op.backwardWeights(bx, bdy, bdw.buffer(), n);
  ctx.finish();
  const auto yRef = forward(s, toDouble(x), toDouble(w));
  EXPECT_TRUE(compareNear("forward", by.read(), yRef, kForwardTol));
  EXPECT_TRUE(compareNear("backwardData", bdx.read(), backwardData(s, toDouble(dy), toDouble(w)), kBackwardTol));
  EXPECT_TRUE(compareNear("backwardWeights", bdw.read(), backwardWeights(s, toDouble(x), toDouble(dy)), kBackwardTol));
  EXPECT_TRUE(by.canaryIntact("forward y"));
  EXPECT_TRUE(bdx.canaryIntact("backwardData dx"));
  EXPECT_TRUE(bdw.canaryIntact("backwardWeights dw"));
  EXPECT_TRUE(bx.canaryIntact("x"));  // inputs are read-only
  EXPECT_TRUE(bdy.canaryIntact("dy"));
  EXPECT_EQ(bx.read(), x);
  return yRef;
}

}  // namespace clps::testing
