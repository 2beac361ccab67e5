// Scalar references (double) of the fused 4D forms: the photometric and spatial references in
// sequence, the definitions the fused kernels are tested against (include/clps/nn/conv4d_fused.hpp).
#include "clps/nn/conv4d_fused.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <string>
#include <vector>

#include "clps/runtime/error.hpp"

namespace clps::nn {
namespace ref {
std::vector<double> firstConv4dPhotometricWeightGradient(const FusedConv4dShape& s, const std::vector<double>& x,
                                                         const std::vector<double>& dy,
                                                         const std::vector<double>& spatialWeights) {
  return conv(ConvPass::BackwardWeights, s.photometric(), x,
              conv(ConvPass::BackwardData, s.spatial(), dy, spatialWeights));
}

std::vector<double> firstConv4dSpatialWeightGradient(const FusedConv4dShape& s, const std::vector<double>& x,
                                                     const std::vector<double>& dy,
                                                     const std::vector<double>& photometricWeights) {
  return conv(ConvPass::BackwardWeights, s.spatial(), conv(ConvPass::Forward, s.photometric(), x, photometricWeights),
              dy);
}

std::vector<double> fusedConv4dForward(const FusedConv4dShape& s, const std::vector<double>& x,
                                       const std::vector<double>& photometricWeights,
                                       const std::vector<double>& spatialWeights) {
  return conv(ConvPass::Forward, s.spatial(), conv(ConvPass::Forward, s.photometric(), x, photometricWeights),
              spatialWeights);
}
}  // namespace ref

}  // namespace clps::nn
