// Training samples cut from objects on disk instead of rendered scenes: DiLiGenT- or
// generic-layout folders (clps::ps::loadFolder) and CyclesPS objects (readCyclesPsObject), each
// with ground-truth normals. The same augmentation as rendered scenes (samples.hpp): a light
// cone and subset, a rotation about the view axis, a global intensity scale; the patch centre
// is drawn uniformly over every object's masked pixels that have a ground-truth normal.
#pragma once

#include <array>
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "clps/ps/observation_map.hpp"
#include "clps/render/samples.hpp"

namespace clps::render {

class CapturedObjects {
 public:
  // Each object must have ground-truth normals and at least `aug.minLights` lights (a training
  // sample needs that many): otherwise a clps::Error naming the object.
  CapturedObjects(std::vector<ps::PhotometricData> objects, const Augmentation& aug);

  // Loads every object under `paths`: a path is an object folder (DiLiGenT / generic layout, or
  // a CyclesPS object: light.txt + images_<set>/, each set present becoming one object), or a
  // folder whose sub-folders are such objects.
  static std::vector<ps::PhotometricData> load(const std::vector<std::filesystem::path>& paths);

  // Thread-safe (const): a pure function of `sampleSeed`.
  void makeSample(uint64_t sampleSeed, const ps::MapGeometry& g, const Augmentation& aug, float* maps,
                  float* normal) const;

  size_t objects() const { return objects_.size(); }
  size_t candidatePixels() const { return candidates_.size(); }
  std::vector<std::string> names() const;

 private:
  std::vector<ps::PhotometricData> objects_;
  std::vector<std::vector<Vec3>> lightDirections_;  // per object, unit
  std::vector<std::array<int, 3>> candidates_;    // (object, row, col)
};

}  // namespace clps::render
