// Normal estimation with a trained network: K_test rotations about the view axis, each decoded
// with the sub-cell centre of mass, rotated back and averaged (docs/method.md).
//
// Two evaluation paths give the same answer for rotations by multiples of 90 degrees:
//  - fullyConvolutional (default): the image is rotated by t about its centre (the observation
//    maps of every pixel of the rotated grid are built on the device, tile by tile), the 4D part
//    runs fully-convolutionally over each tile so that neighbouring pixels share it (about 16 M
//    instead of 109 M multiply-accumulates per pixel at the defaults), the U-Net runs on the
//    tile's pixels as one batch. A pixel's prediction under rotation t is then read from the
//    rotated grid at its (generally fractional) position by bilinear interpolation of the
//    predicted normals over the neighbours whose source lies in the mask; at multiples of 90
//    degrees the position is integral and the result equals per-patch evaluation.
//  - perPatch: every masked pixel's b x b patch, rotated as in training, through the whole network
//    in batches — the definition, and what the authors' code does (slower).
// Memory is bounded by the tile size, not the image size.
// Several ensembles (K_test values) can be computed in one pass: a rotation they share (1/4 of a
// turn belongs to K = 4, 8, 12, 16 and 20) is evaluated once and counted in each; each
// ensemble's result equals that of a run with its K alone.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include "clps/nn/heatmap.hpp"
#include "clps/nn/model_file.hpp"
#include "clps/nn/unet4d.hpp"
#include "clps/ps/observation_map.hpp"
#include "clps/runtime/context.hpp"

namespace clps::infer {

// The model used when none is named: $CLPS_MODEL when set, else `shipped` (the tools: the model in
// the source tree, models/, docs/model-card.md; the Python package: its installed copy).
std::string defaultModelPath(const std::string& shipped = CLPS_SOURCE_DIR "/models/clps-default.safetensors");

struct UNet4dOptions {
  int rotations = 12;      // K_test: rotations by 360/K degrees
  bool perPatch = false;   // the per-patch path instead of the fully-convolutional one
  int tile = 24;           // fully-convolutional: output pixels per tile side
  int batch = 64;          // per-patch: samples per network call (its 4D activations grow with it)
  int pixelStride = 1;     // estimate only masked pixels whose row and column are multiples of it
                           // (evaluation on a regular subset; neighbours still feed the patches)
  nn::HeatmapDecoding decoding = nn::kDefaultInferenceDecoding;  // nn/heatmap.hpp
  // Fully-convolutional: time each stage (EstimateTiming::stages). Every timed stage waits for the
  // queue before and after, so a profiled run is slower than an unprofiled one.
  bool profileStages = false;
};

// Whether pixel (row, col) is estimated under `stride` (UNet4dOptions::pixelStride).
inline bool onPixelGrid(int row, int col, int stride) { return row % stride == 0 && col % stride == 0; }

struct EstimateTiming {
  double seconds = 0;
  long long networkPixels = 0;  // pixels (x rotations) the U-Net evaluated, padding included
  long long frontPixels = 0;    // fully-convolutional: tile pixels (x rotations) the 4D front evaluated
  std::vector<double> rotationSeconds;  // wall time of each distinct rotation, in increasing angle
  // UNet4dOptions::profileStages: seconds per stage, summed over tiles and rotations, in the order
  // first run: "plan rotation (host)", "observation maps", each 4D front layer, "gather", "U-Net",
  // "decode", "read predictions", "interpolate and blend (host)"; and the U-Net's per-layer split.
  std::vector<nn::StepTimer::StepTime> stages, unetLayers;
};

class UNet4dEstimator {
 public:
  UNet4dEstimator(cl::Context& ctx, const nn::ModelFile& model, UNet4dOptions options = {});
  using Progress = std::function<void(size_t, size_t)>;
  // Unit normals [H][W][3] for the ensemble of options.rotations, zero outside the mask (and off
  // the pixel grid). `progress(done, total)` is called per tile/batch.
  std::vector<float> estimate(const ps::PhotometricData& data, const Progress& progress = {},
                              EstimateTiming* timing = nullptr);
  // One normal map per entry of `kTests` (options.rotations is not used), in one pass.
  std::vector<std::vector<float>> estimateEnsembles(const ps::PhotometricData& data, const std::vector<int>& kTests,
                                                    const Progress& progress = {}, EstimateTiming* timing = nullptr);

 private:
  struct Ensembles;
  void fullyConvolutional(const ps::PhotometricData& data, Ensembles& e, const Progress& progress, EstimateTiming& timing);
  void perPatch(const ps::PhotometricData& data, Ensembles& e, const Progress& progress, EstimateTiming& timing);
  cl::Context& ctx_;
  nn::ModelFile model_;
  UNet4dOptions o_;
};

}  // namespace clps::infer
