#include "clps/nn/layer_shapes.hpp"

#include <string>

#include "clps/nn/op_cases.hpp"
#include "clps/nn/unet4d.hpp"
#include "clps/runtime/error.hpp"

namespace clps::nn {
namespace {
void requireKind(const LayerSpec& l, bool ok, const char* wanted) {
  if (!ok) throw clps::Error("layer " + l.name + " is a " + layerKindName(l.kind) + ", not a " + wanted);
}
}  // namespace

Conv2dShape conv2dShape(const LayerSpec& l, int n) {
  requireKind(l, l.kind == LayerKind::Conv3x3 || l.kind == LayerKind::Conv1x1, "2D convolution");
  return {n, l.outSize, l.outSize, l.cin, l.cout, l.kernel, l.relu};
}

TransposedConv2dShape transposedConv2dShape(const LayerSpec& l, int n) {
  requireKind(l, l.kind == LayerKind::TransposedConv3x3, "transposed convolution");
  return {n, l.outSize / 2, l.outSize / 2, l.cin, l.cout, l.relu};
}

PhotometricConvShape photometricConvShape(const LayerSpec& l, int n, int side) {
  requireKind(l, l.kind == LayerKind::PhotometricConv, "photometric convolution");
  const int s = side > 0 ? side : l.spatialIn;
  return {n, s, s, l.outSize, l.cin, l.cout};
}

SpatialConvShape spatialConvShape(const LayerSpec& l, int n, int side) {
  requireKind(l, l.kind == LayerKind::SpatialConv, "spatial convolution");
  const int s = side > 0 ? side : l.spatialIn;
  return {n, s, s, l.outSize, l.cin, l.cout, l.relu};
}

FusedConv4dShape fusedConv4dShape(const LayerSpec& photometric, const LayerSpec& spatial, int n, int side) {
  const PhotometricConvShape p = photometricConvShape(photometric, n, side);
  const SpatialConvShape s = spatialConvShape(spatial, n, side);
  if (p.cout != s.cin || p.bh != s.bh || p.w != s.w)
    throw clps::Error("layers " + photometric.name + " and " + spatial.name + " are not one separable 4D pair");
  return {n, p.bh, p.bw, p.w, p.cin, p.cout, s.cout, s.relu};
}

OpCase layerCase(const LayerSpec& l, int n, int side) {
  switch (l.kind) {
    case LayerKind::PhotometricConv:
      return photometricConvCase(photometricConvShape(l, n, side));
    case LayerKind::SpatialConv:
      return spatialConvCase(spatialConvShape(l, n, side));
    case LayerKind::Conv3x3:
    case LayerKind::Conv1x1:
      return conv2dCase(conv2dShape(l, n));
    case LayerKind::TransposedConv3x3:
      return transposedConv2dCase(transposedConv2dShape(l, n));
  }
  throw clps::Error("layer " + l.name + ": no op for its kind");
}

std::vector<OpCase> fusedPairCases(const LayerSpec& photometric, const LayerSpec& spatial, int n, int side,
                                   bool training) {
  const FusedConv4dShape s = fusedConv4dShape(photometric, spatial, n, side);
  switch (Front4d::pairForm(photometric, s.bh)) {
    case Front4d::PairForm::Fused:
      return {fusedConv4dCase(s, training)};
    case Front4d::PairForm::Combined:
      return {combinedConv4dCase(s, training)};
    case Front4d::PairForm::TwoOps:
      break;
  }
  return {};
}

}  // namespace clps::nn
