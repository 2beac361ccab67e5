// The table the build generates from kernels/ (see cmake/EmbedKernels.cmake).
#pragma once

namespace clps::cl::detail {
struct EmbeddedKernel {
  const char* fileName;
  const char* source;
};
extern const EmbeddedKernel kEmbeddedKernels[];  // terminated by {nullptr, nullptr}
}  // namespace clps::cl::detail
