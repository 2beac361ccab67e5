// Shared by the ops of src/nn: the element-wise and data-movement ops' local size (pool, concat,
// activation, axpy, heat-map, rmsprop), buffer and index checks, and the 4D convolutions' channel
// vectors (photometric, spatial, fused).
#pragma once

#include <cstddef>
#include <limits>
#include <string>

#include "clps/runtime/context.hpp"
#include "clps/runtime/error.hpp"

namespace clps::nn::detail {

// These ops are memory-bound loops with no local memory: 64 work-items per group suit GPUs and
// give PoCL's CPU work-group loops enough iterations.
constexpr size_t kOpsLocalSize = 64;

inline void requireBytes(const cl::Buffer& b, size_t bytes, const char* op, const char* what) {
  if (b.bytes() < bytes)
    throw clps::Error(std::string(op) + ": buffer " + what + " holds " + std::to_string(b.bytes()) + " bytes, needs " +
                      std::to_string(bytes));
}

inline void requireFloats(const cl::Buffer& b, size_t floats, const char* op, const char* what) {
  requireBytes(b, floats * sizeof(float), op, what);
}

// The 4D convolutions' channel vectors: the smallest of 4, 8, 16 lanes that holds c, else 16
// (several vectors), and c padded to whole vectors.
inline int conv4dVectorWidth(int c) {
  return c <= 4 ? 4 : c <= 8 ? 8 : 16;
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
