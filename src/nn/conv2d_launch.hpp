// Internal helpers of the conv2d and transposed_conv2d launchers (src/nn/conv2d.cpp,
// src/nn/transposed_conv2d.cpp).
#pragma once

#include <string>

#include "clps/nn/conv2d.hpp"

#define CLPS_DIV_UP_HOST(a, b) (((a) + (b) - 1) / (b))

namespace clps::nn::detail {

// Throws clps::Error when `b` is empty or holds fewer than `count` floats.
void requireFloats(const cl::Buffer& b, size_t count, const char* what, const std::string& op);

}  // namespace clps::nn::detail
