// The training state of a checkpoint (the model file's training_state metadata, JSON): where a
// run stands and the settings a resume continues with. Its one reader and writer: TrainingState
// parses a model file's state with every type and range check (errors name the file and the
// key, e.g. "run/checkpoint.safetensors: training_state.schedule.decay is not a number in
// (0, 1] (2)") and writes it back; Trainer resumes from it, clps-train reads it only through it.
#pragma once

#include <cstdint>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "clps/train/schedule.hpp"

namespace clps::train {

struct ValidationPoint {
  int64_t step, samples;
  double seconds, meanAngularError;
};

struct WeightAverageState {
  double decay = 0;  // in (0, 1)
  int64_t updates = 0;
  bool warmsUp = true;
};

// The settings a resume takes from its checkpoint unless the caller replaces them (clps-train:
// the options given on its command line): a replaced key is neither used nor checked.
struct ResumeOverrides {
  bool lrBase = false, lrDecay = false, lrEvery = false, lrDecayFrom = false;
  bool validateEvery = false, snapshotEvery = false, logEvery = false;
  // Settings the caller fixes, which must then equal the checkpoint's: the validation set
  // (another would mix two curves), and what defines the run's stream and outputs: its batch,
  // seed and weight average (its decay). A library caller states those three by default;
  // clps-train leaves each to the checkpoint unless its option is given.
  bool validationSamples = false, batch = true, seed = true, weightAverage = true;
};

struct TrainingState {
  // Where the run stands.
  int64_t step = 0, samples = 0, nextBatch = 0;
  double elapsedSeconds = 0;
  std::vector<std::pair<int64_t, double>> lossCurve;
  std::vector<ValidationPoint> validation;
  nlohmann::json initialisedFrom;  // {file, step, samples_seen} of --init's model; null: none
  std::optional<WeightAverageState> weightAverage;
  // What the data stream and the step computed with (a resume must keep them).
  int batch = 0, ranks = 1;
  uint64_t seed = 0;
  // The settings a resume continues with; absent (older checkpoints, or a key the caller
  // replaces) keeps the caller's.
  LearningRateSchedule schedule;
  bool hasSchedule = false, hasDecayFrom = false;
  std::optional<int> validationSamples;
  std::optional<int64_t> validateEverySteps, snapshotEverySteps, logEverySteps;
  bool plot = false;

  // The state of a model file's training_state `st` (`file` names it in errors); the keys
  // `replaced` names are skipped. Throws clps::Error naming the file and the key.
  static TrainingState parse(const nlohmann::json& st, const std::string& file, const ResumeOverrides& replaced = {});
  // The training_state JSON (learning_rate: the schedule's rate at `samples`, for readers).
  nlohmann::json toJson() const;
};

}  // namespace clps::train
