// Training samples rendered on the fly: a random scene (geometry, materials, lights, sensor)
// and, from it, samples with the paper's augmentation (method.md, training-data.md):
//   - a maximum light angle T drawn in [minAngle, maxAngle] degrees, the lights within T of the
//     view axis shuffled, the first n kept, n drawn in [minLights, min(maxLights, N_T)]; one
//     subset for every pixel of the patch;
//   - a rotation by 360 k / rotations degrees about the view axis, k drawn in [0, rotations):
//     lights rotated exactly, the patch sampled on the rotated grid with bicubic interpolation,
//     the target normal rotated (clps::ps::buildPatch); quarter turns are exact;
//   - a global intensity scale drawn log-uniformly in [minScale, maxScale].
// Only the pixels a sample needs are rendered, and only under the sample's lights: the
// (2r+1)^2 crop around the centre (r = b/2 for quarter turns, ceil(floor(b/2) sqrt 2) + 2 otherwise) is
// rendered into a small clps::ps::PhotometricData from which buildPatch builds the maps.
//
// Observation values: the sensor's reading divided by the light's WRITTEN (calibrated)
// intensity; cells from the WRITTEN directions, which differ from the rendered ones by the
// simulated calibration error: what a network sees on a real rig.
#pragma once

#include <cstdint>
#include <memory>
#include <vector>

#include "clps/ps/observation_map.hpp"
#include "clps/render/geometry.hpp"
#include "clps/render/random.hpp"
#include "clps/render/renderer.hpp"

namespace clps::render {

struct Augmentation {
  double minAngle = 20, maxAngle = 90;  // degrees
  int minLights = 50, maxLights = 1000;
  int rotations = 12;                   // K_train; 1 turns rotation off
  double minScale = 0.5, maxScale = 2;  // global intensity scale
};

// One sample's draw of the augmentation, in this order from `rng`: the rotation (360 k / rotations
// degrees), the maximum light angle, the shuffled lights inside it, their number, the intensity
// scale. `lightAngles`: each light's angle to the view axis, degrees. With `atLeastMinimum`
// (captured data, whose lights may cluster near the view axis or far from it) a cone holding
// fewer than min(minLights, N) lights is replaced by the min(minLights, N) nearest the axis.
struct AugmentationDraw {
  ps::ViewRotation rotation;
  std::vector<int> lights;
  double scale = 1;
};
AugmentationDraw drawAugmentation(Rng& rng, const std::vector<double>& lightAngles, const Augmentation& aug,
                                  bool atLeastMinimum = false);

// How training scenes are drawn.
struct SceneGenerator {
  int gridSize = 64;                      // scene grid, pixels (samples keep a margin from its border)
  int minLights = 1000, maxLights = 1300;  // per scene, uniform over the hemisphere
  double lightJitterDegrees = 2;           // CyclesPS-style jitter of the uniform pattern
  double minIntensity = 0.5, maxIntensity = 1.5;
  double calibrationDirectionDegrees = 1.0;  // written directions differ by up to ~this (Gaussian sigma drawn in [0, it])
  double calibrationIntensity = 0.03;        // written intensities differ by up to ~this (relative sigma)
  double maxAmbient = 0.03;                  // ambient level drawn in [0, maxAmbient] of the mean intensity
  bool noise = true;                         // shot + read noise, saturation, quantisation
  SceneSampling sampling;
  RenderOptions render;
};

// One random scene and everything needed to cut samples from it. Not thread-safe: one per thread.
class TrainingScene {
 public:
  TrainingScene(const SceneGenerator& gen, uint64_t sceneSeed);
  // Fills maps ([b][b][w][w]) and normal ([3]) of one sample, a pure function of the scene and
  // `sampleSeed`.
  void makeSample(uint64_t sampleSeed, const ps::MapGeometry& g, const Augmentation& aug, float* maps, float* normal);

  const SurfaceGrid& grid() const { return grid_; }
  const LightSet& renderedLights() const { return rendered_; }
  const LightSet& writtenLights() const { return written_; }
  size_t candidatePixels() const { return candidates_.size(); }

 private:
  SceneGenerator gen_;
  SurfaceGrid grid_;
  LightSet rendered_, written_;
  SensorModel sensor_;
  float ambient_ = 0;
  double meanIntensity_ = 1;
  std::vector<double> writtenAngle_;
  std::vector<std::array<int, 2>> candidates_;  // (row, col) of pixels a sample may be centred on
  std::unique_ptr<SceneRenderer> renderer_;
  ps::PhotometricData crop_;
};

}  // namespace clps::render
