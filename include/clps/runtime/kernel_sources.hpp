// Kernel sources: kernels/*.cl and kernels/*.clh, embedded into the library at build time
// (cmake/EmbedKernels.cmake). Setting CLPS_KERNEL_DIR to a folder makes every lookup read that
// folder instead, to iterate on kernels without rebuilding.
#pragma once

#include <string>
#include <vector>

namespace clps::cl {

// Text of kernels/<fileName> ("conv2d.cl", "common.clh"). Throws clps::Error when there is none.
std::string kernelSource(const std::string& fileName);

// Names of the embedded kernel families (the .cl files, without the extension), sorted.
std::vector<std::string> kernelFamilies();

}  // namespace clps::cl
