// The heat-map head of the network (docs/method.md, "Heat-map target and decoding";
// kernels/heatmap_loss.cl): the Gaussian target built on the device from ground-truth normals,
// the MSE loss with its gradient, and the decoding of predicted heat-maps into normals.
//
// Layouts: heat-maps [N][w][w] (row y = the v axis, column x = the u axis), normals [N][3].
// Target: u = (n_x + 1)(w - 1)/2, v = (n_y + 1)(w - 1)/2 unrounded,
//   T(y, x) = 100 exp(-((x - u)^2 + (y - v)^2) / (2 sigma^2)) / (2 pi sigma^2), sigma = 2.
// Loss = mean over the N*w*w cells of (pred - T)^2; gradient 2 (pred - T) / (N w w).
#pragma once

#include <array>
#include <string>
#include <vector>

#include "clps/runtime/context.hpp"

namespace clps::nn {

struct HeatmapSettings {
  float sigma = 2.0f;    // cells
  float scale = 100.0f;  // the target is scale x the normal density
};

class HeatmapLoss {
 public:
  HeatmapLoss(cl::Context& ctx, int batch, int w, HeatmapSettings settings = {});
  int batch() const { return n_; }
  int w() const { return w_; }

  // Writes grad = d loss / d pred and the loss into lossBuffer() (one float), reduced on the device.
  void forwardBackward(const cl::Buffer& pred, const cl::Buffer& normals, cl::Buffer& grad);
  const cl::Buffer& lossBuffer() const { return loss_; }
  float readLoss() const;  // blocking read of lossBuffer()
  // The target heat-maps themselves ([N][w][w]), for inspection and tests.
  void target(const cl::Buffer& normals, cl::Buffer& out);

 private:
  cl::Context& ctx_;
  int n_, w_;
  HeatmapSettings settings_;
  cl::Buffer partial_, loss_;
  cl::Kernel grad_, reduce_, target_;
};

// How a heat-map's sub-cell peak is found (ref::decodeHeatmap): the paper's 5x5 centre of mass,
// or the log-parabola vertex of the window's central row and column sums (exact for a Gaussian).
enum class HeatmapDecoding { CentreOfMass, LogParabola };
// What inference and `clps-train --evaluate` use unless told otherwise: chosen on synthetic
// validation data (docs/model-card.md). The trainer's own validation record stays CentreOfMass,
// so every recorded curve is comparable with the paper's decoding.
inline constexpr HeatmapDecoding kDefaultInferenceDecoding = HeatmapDecoding::LogParabola;
// "com" / "log-parabola"; parse throws clps::Error naming the accepted values.
std::string decodingName(HeatmapDecoding d);
HeatmapDecoding parseDecoding(const std::string& name);

// Heat-maps -> unit normals on the device ([N][w][w] -> [N][3]); see ref::decodeHeatmap.
class HeatmapDecoder {
 public:
  HeatmapDecoder(cl::Context& ctx, int batch, int w,
                 HeatmapDecoding decoding = HeatmapDecoding::CentreOfMass);  // w >= 3
  void decode(const cl::Buffer& maps, cl::Buffer& normals);

 private:
  cl::Context& ctx_;
  int n_, w_;
  HeatmapDecoding decoding_;
  cl::Kernel kernel_;
};

namespace ref {
// Sub-cell position (u, v) of a normal's direction on the w x w map (unrounded).
std::array<double, 2> normalToCell(const std::array<double, 3>& n, int w);
// Target heat-maps [N][w][w] for normals [N][3].
std::vector<double> heatmapTarget(const std::vector<double>& normals, int n, int w, HeatmapSettings s = {});
// Mean squared error against the target; writes the gradient when grad is not null.
double heatmapLoss(const std::vector<double>& pred, const std::vector<double>& normals, int n, int w,
                   std::vector<double>* grad = nullptr, HeatmapSettings s = {});
// One heat-map [w][w] -> unit normal: the argmax cell (first in row-major order on ties); the
// centre of mass of the 5x5 window around it, with values reflected at the map border (cell -k
// reads cell k, cell w-1+k reads cell w-1-k, positions kept unreflected) and negative values
// counted as 0, gives the sub-cell (u, v) (the argmax cell itself when the window holds no
// positive mass); n_x = 2u/(w-1) - 1, n_y = 2v/(w-1) - 1, n_z = sqrt(max(0, 1 - n_x^2 - n_y^2)),
// normalised. w >= 3. LogParabola replaces, per axis, the centre of mass by the vertex of the
// parabola through the logarithms of the window's three central column (row) sums around the
// argmax: offset 0.5 (ln m[-1] - ln m[1]) / (ln m[-1] - 2 ln m[0] + ln m[1]) clamped to [-1, 1]
// (exact for a sampled Gaussian); the centre of mass stays where the argmax lies on the map
// border, a sum is not positive or the denominator is not negative. A map holding a NaN or an
// infinity decodes to (NaN, NaN, NaN), a flat one (every cell equal: no peak) to (0, 0, 0), "no
// answer" (the estimator refuses a model whose maps are either everywhere).
std::array<double, 3> decodeHeatmap(const double* map, int w, HeatmapDecoding decoding = HeatmapDecoding::CentreOfMass);
}  // namespace ref

}  // namespace clps::nn
