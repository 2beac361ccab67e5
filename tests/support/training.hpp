// The tests' small training run: a tiny model and quick scenes (few lights, a small grid), so a
// step takes a fraction of a second on PoCL. Shared by the trainer's and the MPI trainer's tests;
// each sets what it varies (threads, validation, ranks, stop condition) on the result.
#pragma once

#include <filesystem>

#include "clps/train/trainer.hpp"

namespace clps::testing {

inline train::TrainerOptions smallTrainerOptions(const std::filesystem::path& out) {
  train::TrainerOptions o;
  o.model.w = 16;
  o.model.f = 4;
  o.batch = 4;
  o.seed = 11;
  o.dataThreads = 2;
  o.validationSamples = 8;
  o.validateEverySteps = 2;
  o.logEverySteps = 1;
  o.checkpointEverySeconds = 1e9;
  o.quiet = true;
  o.outDir = out;
  o.data.scenes.gridSize = 24;
  o.data.scenes.minLights = 120;
  o.data.scenes.maxLights = 160;
  o.data.augmentation.minLights = 20;
  o.data.augmentation.maxLights = 100;
  o.data.scenesPerBlock = 2;
  o.data.samplesPerScene = 4;
  return o;
}

}  // namespace clps::testing
