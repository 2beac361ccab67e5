// Shared by the ops of src/nn (the convention of include/clps/nn/op.hpp): the batch of a call,
// buffer and index checks, the element-wise and data-movement ops' local size (pool, concat,
// activation, heat-map, rmsprop), and the 4D convolutions' channel vectors (photometric,
// spatial, fused).
#pragma once

#include <algorithm>
#include <cstddef>
#include <limits>
#include <string>
#include <type_traits>

#include "clps/nn/op.hpp"
#include "clps/runtime/context.hpp"
#include "clps/runtime/error.hpp"

namespace clps::nn::detail {

// The element-wise and data-movement ops' work-group (device table: elementwise.local).
inline size_t elementwiseLocal(const cl::Context& ctx) { return ctx.params().elementwise.local; }

// The 4D convolutions' small one-dimensional launches (packing weights, reducing partial sums,
// contracting correlations): `items` work-items in work-groups of the device table's
// conv4d.pack_local.
inline void launchSmall(const cl::Context& ctx, const cl::Kernel& kernel, size_t items) {
  const size_t local = ctx.params().conv4d.packLocal;
  cl::launch(ctx, kernel, cl::roundUp(items, local), local);
}

// ceil(a / b) for a >= 0, b > 0, in the type the arguments promote to.
template <class A, class B>
constexpr auto divUp(A a, B b) {
  return (a + b - 1) / b;
}

// The batch of one call (op.hpp): kBuiltBatch means the batch the op was built for; otherwise
// 1..built, else a clps::Error naming the op (`op`: a name, or a callable returning one, called
// only to report the error).
template <class OpName>
int callBatch(int n, int built, const OpName& op) {
  if (n == kBuiltBatch) return built;
  if (n < 1 || n > built) {
    std::string name;
    if constexpr (std::is_invocable_v<OpName>) name = op();
    else name = op;
    throw clps::Error(name + ": batch " + std::to_string(n) + " outside 1.." + std::to_string(built) +
                      " (the batch it was built for)");
  }
  return n;
}

// Throws clps::Error when buffer `what` of `op` is empty or holds fewer than `bytes` bytes.
inline void requireBytes(const cl::Buffer& b, size_t bytes, const std::string& op, const char* what) {
  if (bytes > 0 && !b) throw clps::Error(op + ": buffer " + what + " is empty");
  if (b.bytes() < bytes)
    throw clps::Error(op + ": buffer " + what + " holds " + std::to_string(b.bytes()) + " bytes, needs " +
                      std::to_string(bytes));
}

inline void requireFloats(const cl::Buffer& b, size_t floats, const std::string& op, const char* what) {
  requireBytes(b, floats * sizeof(float), op, what);
}

// The three buffers of one pass of a convolution, by their roles in op.hpp: forward(x, weights,
// y), backwardData(dy, weights, dx), backwardWeights(x, dy, dweights); `s` is the shape at the
// call's batch. The message ("<op> <pass>: buffer <name> holds ...") is built only on failure.
template <class Shape>
void requirePassBuffers(ConvPass pass, const Shape& s, const cl::Buffer& first, const cl::Buffer& second,
                        const cl::Buffer& out, const char* op) {
  const size_t in = s.inputCount(), weights = s.weightCount(), y = s.outputCount();
  size_t floats[3] = {in, weights, y};
  const char* names[3] = {"x", "weights", "y"};
  if (pass == ConvPass::BackwardData) floats[0] = y, floats[2] = in, names[0] = "dy", names[2] = "dx";
  if (pass == ConvPass::BackwardWeights) floats[1] = y, floats[2] = weights, names[1] = "dy", names[2] = "dweights";
  const cl::Buffer* buffers[3] = {&first, &second, &out};
  for (int i = 0; i < 3; ++i)
    if (!*buffers[i] || buffers[i]->bytes() < floats[i] * sizeof(float))
      requireFloats(*buffers[i], floats[i], std::string(op) + " " + convPassName(pass), names[i]);
}

// The prelude of a convolution's pass: its shape at the call's batch (callBatch, `batchName`
// naming the op in that error), its three buffers checked (requirePassBuffers, `op`).
template <class Shape, class OpName>
Shape passShape(const Shape& built, int n, ConvPass pass, const cl::Buffer& first, const cl::Buffer& second,
                const cl::Buffer& out, const char* op, const OpName& batchName) {
  Shape s = built;
  s.n = callBatch(n, built.n, batchName);
  requirePassBuffers(pass, s, first, second, out, op);
  return s;
}
template <class Shape>
Shape passShape(const Shape& built, int n, ConvPass pass, const cl::Buffer& first, const cl::Buffer& second,
                const cl::Buffer& out, const char* op) {
  return passShape(built, n, pass, first, second, out, op, op);
}

// A 4D convolution's vector over c channels: the narrowest of 4, 8, 16 lanes that holds them, at
// most `widest` (the op's max_vector entry of the device table); c is padded to whole vectors.
inline int conv4dVectorWidth(int widest, int c) {
  return std::min(widest, c <= 4 ? 4 : c <= 8 ? 8 : 16);
}
inline int paddedChannels(int c, int vec) {
  return (c + vec - 1) / vec * vec;
}

// Kernels index with int: every tensor must stay below 2^31 elements.
inline int checkedInt(size_t n, const char* op) {
  if (n > static_cast<size_t>(std::numeric_limits<int>::max()))
    throw clps::Error(std::string(op) + ": " + std::to_string(n) + " elements exceed the 32-bit index range");
  return static_cast<int>(n);
}

}  // namespace clps::nn::detail
