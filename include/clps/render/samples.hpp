// Training samples rendered on the fly: a random scene (geometry, materials, lights, sensor)
// and, from it, samples with the augmentation (docs/samples.md section 1):
//   - a maximum light angle T drawn in [minAngle, maxAngle] degrees and the lights within T of
//     the view axis; sometimes only those on one side of a line through the view axis, or those
//     clustered around one of them (own captures' rigs); then n of them, n drawn log-uniformly
//     from 8 lights or uniformly from 50 (the paper's draw) up to min(maxLights, N_T), at random
//     or spread evenly (farthest-point); one subset for every pixel of the patch;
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
struct PooledMeshScene;
}

namespace clps::render {

// The defaults are the capture-like recipe; the paper's is sparseChance = 0 and the other
// chances 0.
struct Augmentation {
  double minAngle = 20, maxAngle = 90;  // degrees
  // n: with sparseChance log-uniform in [minLights, ...] (own captures' sparse rigs), else the
  // paper's draw, uniform in [min(denseMinLights, N), ...]; at most maxLights.
  int minLights = 8, maxLights = 1000;
  double sparseChance = 0.5;
  int denseMinLights = 50;
  double oneSidedChance = 0.2;   // keep the lights on one side of a line through the view axis
  double clusteredChance = 0.1;  // keep the lights within 10-35 degrees of one of them
  double spreadChance = 0.3;     // n <= kMaxSpreadLights: the n spread evenly, not at random
  static constexpr int kMaxSpreadLights = 64;
  int rotations = 12;                   // K_train; 1 turns rotation off
  double minScale = 0.5, maxScale = 2;  // global intensity scale
  void useAllLights();  // every light below 90 degrees, no selection: the paper's validation
};

// One sample's draw of the augmentation, in this order from `rng`: the rotation (360 k / rotations
// degrees), the maximum light angle, the one-sided or clustered selection (when drawn), the
// shuffled lights, their number, their spread, the intensity scale. `lights`: the (written)
// unit directions. A selection that keeps fewer than min(minLights, N) lights is replaced by the
// min(minLights, N) lights nearest the view axis (captured rigs may hold few lights inside a
// narrow cone; rendered scenes have ~1,000 over the hemisphere and rarely need it).
struct AugmentationDraw {
  ps::ViewRotation rotation;
  std::vector<int> lights;
  double scale = 1;
};
AugmentationDraw drawAugmentation(Rng& rng, const std::vector<Vec3>& lights, const Augmentation& aug);

// `count` of `candidates` (indices into `lights`) spread evenly over their directions: greedy
// farthest-point selection starting from candidates[0] (each next light the one whose nearest
// chosen light is farthest; ties to the earlier candidate), each candidate at most once (repeated
// directions come last). count >= candidates.size(): all.
std::vector<int> spreadLights(const std::vector<Vec3>& lights, const std::vector<int>& candidates, int count);

// How training scenes are drawn.
// The capture-like recipe: exposures that leave dark pixels a handful of grey levels, 8-bit half
// the time, light intensities spread as real rigs' are, dark and painted albedos, concavities.
struct SceneGenerator {
  // Samples keep this many pixels from the grid's border: a 5 x 5 patch's crop radius after any
  // rotation, plus slack; so a grid needs at least kMinGridSize pixels a side.
  static constexpr int kMargin = 2 + 3 + 4;  // 2 + ceil(2 sqrt 2) + 4
  static constexpr int kMinGridSize = 2 * kMargin + 1;
  int gridSize = 64;                       // scene grid, pixels (>= kMinGridSize)
  int minLights = 1000, maxLights = 1300;  // per scene, uniform over the hemisphere
  double lightJitterDegrees = 2;           // CyclesPS-style jitter of the uniform pattern
  // Light intensities: log-uniform in [R^-1/2, R^1/2], the ratio R drawn log-uniformly in
  // [1, maxIntensityRatio] per scene (DiLiGenT's rig spans about 10:1).
  double maxIntensityRatio = 10;
  double calibrationDirectionDegrees = 1.0;  // written directions differ by up to ~this (Gaussian sigma drawn in [0, it])
  double calibrationIntensity = 0.03;        // written intensities differ by up to ~this (relative sigma)
  double maxAmbient = 0.03;                  // ambient level drawn in [0, maxAmbient] of the mean intensity
  bool noise = true;                         // shot + read noise, saturation, quantisation
  // Exposure, from `exposureProbePixels` candidate pixels' brightest values under all lights:
  // their median is put at a level drawn log-uniformly in [minExposureLevel, maxExposureLevel]
  // of full scale (DiLiGenT's objects: 7-21%; its 8-bit pot1 crop 7%); highlights above full
  // scale saturate, which also bounds a sample's dynamic range (at most 1 / level times the
  // median peak), as the exposure of a real capture does.
  double minExposureLevel = 0.05, maxExposureLevel = 0.35;
  int exposureProbePixels = 24;
  double eightBitChance = 0.5;  // 8-bit quantisation, else 16-bit
  SceneSampling sampling = captureLikeSampling();
  RenderOptions render;

  static SceneSampling captureLikeSampling() {
    SceneSampling s;
    s.baseColour = {0.02, 0.3};
    s.patternChance = 0.25;
    s.concaveChance = 0.25;
    return s;
  }
};

// One random scene and everything needed to cut samples from it. Not thread-safe: one per thread.
class TrainingScene {
 public:
  TrainingScene(const SceneGenerator& gen, uint64_t sceneSeed);
  // A sample's own draw over a pooled mesh scene (mesh_samples.hpp): the scene's geometry,
  // materials and light directions are the pooled render's; the light intensities, calibration
  // error, ambient level, exposure and sensor are drawn from `drawSeed` with `gen`'s ranges.
  // Grey: the pooled render holds one channel.
  TrainingScene(const SceneGenerator& gen, uint64_t drawSeed, std::shared_ptr<const PooledMeshScene> pooled);
  // Fills maps ([b][b][w][w]) and normal ([3]) of one sample, a pure function of the scene and
  // `sampleSeed`.
  void makeSample(uint64_t sampleSeed, const ps::MapGeometry& g, const Augmentation& aug, float* maps, float* normal);

  // The sensor's readings of pixel (row, col) under `lights` (indices into the scene's lights):
  // fractions of full scale after exposure, noise (from `rng`), clipping and quantisation,
  // [count][channels]. What samples are made of (divided by exposure and written intensity).
  void readPixel(int row, int col, const int* lights, int count, Rng& rng, float* readings);

  const SurfaceGrid& grid() const { return grid_; }
  const SensorModel& sensor() const { return sensor_; }
  double exposureLevel() const { return exposureLevel_; }  // the drawn level of the probed median
  const std::vector<std::array<int, 2>>& candidates() const { return candidates_; }
  const LightSet& renderedLights() const { return rendered_; }
  const LightSet& writtenLights() const { return written_; }

 private:
  // The values before the sensor: light intensity applied, ambient added, [count][channels].
  void sceneValues(int row, int col, const int* lights, int count, float* values);
  // The draws shared by both kinds of scene, after the light directions: intensities, written
  // lights, ambient, exposure (from the candidates' values), sensor.
  void drawLightsAndSensor(Rng& rng, double intensityRatio);
  int channels() const;
  bool covered(int row, int col) const;
  Vec3 normalAt(int row, int col) const;

  SceneGenerator gen_;
  SurfaceGrid grid_;
  LightSet rendered_, written_;
  SensorModel sensor_;
  float ambient_ = 0;
  double meanIntensity_ = 1, exposureLevel_ = 1;
  std::vector<std::array<int, 2>> candidates_;  // (row, col) of pixels a sample may be centred on
  std::unique_ptr<SceneRenderer> renderer_;       // a height-field scene
  std::shared_ptr<const PooledMeshScene> pooled_;  // or a pooled mesh scene
  int width_ = 0, height_ = 0;
  ps::PhotometricData crop_;
};

}  // namespace clps::render
