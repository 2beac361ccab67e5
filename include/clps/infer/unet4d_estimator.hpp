// Normal estimation with a trained network: K_test rotations about the view axis, each decoded
// with the sub-cell centre of mass, rotated back and averaged (method.md).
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
#pragma once

#include <functional>
#include <vector>

#include "clps/nn/model_file.hpp"
#include "clps/ps/observation_map.hpp"
#include "clps/runtime/context.hpp"

namespace clps::infer {

struct Unet4dOptions {
  int rotations = 12;      // K_test: rotations by 360/K degrees
  bool perPatch = false;   // the per-patch path instead of the fully-convolutional one
  int tile = 24;           // fully-convolutional: output pixels per tile side
  int batch = 64;          // per-patch: samples per network call (its 4D activations grow with it)
};

struct EstimateTiming {
  double seconds = 0;
  long long networkPixels = 0;  // pixels (x rotations) the U-Net evaluated, padding included
};

class Unet4dEstimator {
 public:
  Unet4dEstimator(cl::Context& ctx, const nn::ModelFile& model, Unet4dOptions options = {});
  // Unit normals [H][W][3], zero outside the mask. `progress(done, total)` is called per tile/batch.
  std::vector<float> estimate(const ps::PhotometricData& data,
                              const std::function<void(size_t, size_t)>& progress = {}, EstimateTiming* timing = nullptr);

 private:
  std::vector<float> fullyConvolutional(const ps::PhotometricData& data, const std::function<void(size_t, size_t)>& progress,
                                        EstimateTiming& timing);
  std::vector<float> perPatch(const ps::PhotometricData& data, const std::function<void(size_t, size_t)>& progress,
                              EstimateTiming& timing);
  cl::Context& ctx_;
  nn::ModelFile model_;
  Unet4dOptions o_;
};

}  // namespace clps::infer
