#include "clps/nn/layer_shapes.hpp"

#include <string>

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

}  // namespace clps::nn
