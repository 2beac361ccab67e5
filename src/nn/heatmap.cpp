#include "clps/nn/heatmap.hpp"

#include <algorithm>
#include <cmath>

#include "nn/ops_common.hpp"

namespace clps::nn {
namespace {
// LOSS_WG of kernels/heatmap_loss.cl: the loss reduction's work-group (device table).
size_t reduceGroup(const cl::Context& ctx) { return ctx.params().elementwise.lossReduceGroup; }
std::string reduceOptions(const cl::Context& ctx) { return "-DLOSS_WG=" + std::to_string(reduceGroup(ctx)); }
}  // namespace

HeatmapLoss::HeatmapLoss(cl::Context& ctx, int batch, int w, HeatmapSettings settings)
    : ctx_(ctx), n_(batch), w_(w), settings_(settings) {
  if (batch < 1 || w < 1) throw clps::Error("heat-map loss: bad batch " + std::to_string(batch) + " or w " + std::to_string(w));
  detail::checkedInt(static_cast<size_t>(batch) * w * w, "heat-map loss");
  partial_ = cl::Buffer(ctx, static_cast<size_t>(batch) * w * sizeof(float));
  loss_ = cl::Buffer(ctx, sizeof(float));
  grad_ = ctx.kernel("heatmap_loss", "heatmap_mse_grad", reduceOptions(ctx));
  reduce_ = ctx.kernel("heatmap_loss", "heatmap_mse_reduce", reduceOptions(ctx));
  target_ = ctx.kernel("heatmap_loss", "heatmap_target", reduceOptions(ctx));
}

void HeatmapLoss::forwardBackward(const cl::Buffer& pred, const cl::Buffer& normals, cl::Buffer& grad) {
  const size_t cells = static_cast<size_t>(n_) * w_ * w_;
  detail::requireBytes(pred, cells * 4, "heat-map loss", "pred");
  detail::requireBytes(normals, static_cast<size_t>(n_) * 3 * 4, "heat-map loss", "normals");
  detail::requireBytes(grad, cells * 4, "heat-map loss", "grad");
  const int rows = n_ * w_;
  grad_.setArgs(pred, normals, grad, partial_, n_, w_, settings_.sigma, settings_.scale);
  cl::launch(ctx_, grad_, static_cast<size_t>(rows), detail::elementwiseLocal(ctx_));
  reduce_.setArgs(partial_, loss_, rows, static_cast<float>(1.0 / static_cast<double>(cells)));
  cl::launch(ctx_, reduce_, reduceGroup(ctx_), reduceGroup(ctx_));
}

float HeatmapLoss::readLoss() const {
  float v = 0;
  loss_.read(&v, sizeof(float));
  return v;
}

void HeatmapLoss::target(const cl::Buffer& normals, cl::Buffer& out) {
  detail::requireBytes(normals, static_cast<size_t>(n_) * 3 * 4, "heat-map target", "normals");
  detail::requireBytes(out, static_cast<size_t>(n_) * w_ * w_ * 4, "heat-map target", "out");
  target_.setArgs(normals, out, n_, w_, settings_.sigma, settings_.scale);
  cl::launch(ctx_, target_, static_cast<size_t>(n_) * w_, detail::elementwiseLocal(ctx_));
}

std::string decodingName(HeatmapDecoding d) { return d == HeatmapDecoding::LogParabola ? "log-parabola" : "com"; }

HeatmapDecoding parseDecoding(const std::string& name) {
  if (name == "com") return HeatmapDecoding::CentreOfMass;
  if (name == "log-parabola") return HeatmapDecoding::LogParabola;
  throw clps::Error("heat-map decoding '" + name + "': expected com or log-parabola");
}

HeatmapDecoder::HeatmapDecoder(cl::Context& ctx, int batch, int w, HeatmapDecoding decoding)
    : ctx_(ctx),
      n_(batch),
      w_(w),
      decoding_(decoding),
      kernel_(ctx.kernel("heatmap_loss", "heatmap_decode", reduceOptions(ctx))) {
  if (batch < 1 || w < 3) throw clps::Error("heat-map decoder: needs batch >= 1 and w >= 3, got " + std::to_string(batch) +
                                            ", " + std::to_string(w));
  detail::checkedInt(static_cast<size_t>(batch) * w * w, "heat-map decoder");
}

void HeatmapDecoder::decode(const cl::Buffer& maps, cl::Buffer& normals) {
  detail::requireBytes(maps, static_cast<size_t>(n_) * w_ * w_ * 4, "heat-map decoder", "maps");
  detail::requireBytes(normals, static_cast<size_t>(n_) * 3 * 4, "heat-map decoder", "normals");
  kernel_.setArgs(maps, normals, n_, w_, decoding_ == HeatmapDecoding::LogParabola ? 1 : 0);
  // Few, long work-items (one per map): a small group keeps both CPU cores busy for small batches.
  cl::launch(ctx_, kernel_, static_cast<size_t>(n_), ctx_.params().elementwise.decodeLocal);
}

}  // namespace clps::nn
