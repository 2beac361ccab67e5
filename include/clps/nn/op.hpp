// The convention every op of include/clps/nn follows (docs/architecture.md, "Adding an op").
//
// - Built once per shape: the constructor validates the shape (Shape::validate(), a clps::Error
//   naming the bad field), compiles or fetches its kernels and allocates its scratch buffers.
// - The passes only set arguments and enqueue on ctx.queue(): they neither block nor allocate;
//   outputs are overwritten unless a pass says it accumulates. Not thread-safe (kernel arguments
//   are state): one object per thread.
// - Passes and buffers are named alike everywhere: forward(x, weights, y),
//   backwardData(dy, weights, dx), backwardWeights(x, dy, dweights); dy is the gradient w.r.t.
//   the pre-ReLU output where the forward fuses a ReLU (the model applies ReLU's backward).
// - The batch of a call: the last argument `n`, kBuiltBatch (the default) for the batch the op
//   was built for, else 1..that batch; buffers must hold at least that batch and may be larger.
// - The shape descriptor (a struct <Op>Shape) gives the element counts (inputCount, outputCount,
//   weightCount), the FLOP and compulsory bytes of one pass, describe(), validate(); the scalar
//   double references are in namespace ref, declared in the op's header and defined in
//   src/nn/<op>_ref.cpp; the op's case (clps/nn/op_cases.hpp) is what tests and benchmarks use.
#pragma once

namespace clps::nn {

// How closely an op's float passes must match its double references, element-wise
// |got - ref| <= atol + rtol |ref|: what the one checker of the op tests and of clps-bench's
// checks before timing (clps/nn/op_case.hpp, checkOpCase) requires.
struct Tolerance {
  double atol, rtol;
};
constexpr Tolerance kForwardTol{1e-5, 1e-4};   // forward passes
constexpr Tolerance kBackwardTol{1e-4, 1e-3};  // gradients

// The batch an op was built for (the default `n` of every pass).
constexpr int kBuiltBatch = 0;

enum class ConvPass { Forward, BackwardData, BackwardWeights };
const char* convPassName(ConvPass pass);  // "forward", "backward_data", "backward_weights"

// Each convolution's scalar reference is one function of the pass, ref::conv(pass, shape, a, b)
// (double accumulation, sizes as in the shape, one overload per shape beside its op), whose
// operands are those of the op's pass: Forward (x, weights) -> y, BackwardData (dy, weights)
// -> dx, BackwardWeights (x, dy) -> dweights.

}  // namespace clps::nn
