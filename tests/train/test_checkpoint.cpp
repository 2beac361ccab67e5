// The checkpoint's training state (clps/train/checkpoint.hpp): what it writes it reads back, every
// bad key is an error naming the file and the key, a key the caller replaces is not read, and an
// older checkpoint without the settings keys leaves them to the caller.
#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <string>

#include "clps/runtime/error.hpp"
#include "clps/train/checkpoint.hpp"
#include "support/errors.hpp"

using namespace clps;
using clps::train::TrainingState;

namespace {

TrainingState fullState() {
  TrainingState s;
  s.step = 7, s.samples = 28, s.nextBatch = 7, s.elapsedSeconds = 12.5;
  s.lossCurve = {{1, 0.5}, {7, 0.25}};
  s.validation = {{0, 0, 0.1, 40.0}, {7, 28, 12.0, 30.5}};
  s.initialisedFrom = {{"file", "model.safetensors"}, {"step", 100}, {"samples_seen", 400}};
  s.weightAverage = train::WeightAverageState{0.9, 7, false};
  s.batch = 4, s.ranks = 2, s.seed = 11;
  s.schedule = {2e-4, 0.5, 2, 8};
  s.hasSchedule = s.hasDecayFrom = true;
  s.validationSamples = 3, s.validateEverySteps = 1, s.snapshotEverySteps = 0, s.logEverySteps = 2;
  s.plot = true;
  return s;
}

// The state's JSON with `edit` applied, parsed as the file "run/f.safetensors".
TrainingState parseEdited(const std::function<void(nlohmann::json&)>& edit, const train::ResumeOverrides& replaced = {}) {
  nlohmann::json j = fullState().toJson();
  edit(j);
  return TrainingState::parse(j, "run/f.safetensors", replaced);
}

}  // namespace

TEST(Checkpoint, WhatItWritesItReadsBack) {
  const TrainingState s = fullState();
  const nlohmann::json j = s.toJson();
  EXPECT_DOUBLE_EQ(j["learning_rate"].get<double>(), 2e-4 * std::pow(0.5, 10));  // (28 - 8) / 2 decays
  const TrainingState r = TrainingState::parse(j, "f");
  EXPECT_EQ(r.toJson(), j);
  EXPECT_EQ(r.step, 7);
  EXPECT_EQ(r.validation.size(), 2u);
  EXPECT_EQ(r.validation[1].meanAngularError, 30.5);
  EXPECT_EQ(r.lossCurve, s.lossCurve);
  ASSERT_TRUE(r.weightAverage);
  EXPECT_EQ(r.weightAverage->updates, 7);
  EXPECT_FALSE(r.weightAverage->warmsUp);
  EXPECT_EQ(r.schedule.decayFromSamples, 8);
  EXPECT_EQ(*r.validationSamples, 3);
  EXPECT_EQ(r.initialisedFrom["step"], 100);
}

TEST(Checkpoint, EveryBadKeyIsAnErrorNamingTheFileAndTheKey) {
  using J = nlohmann::json;
  const std::vector<std::pair<std::function<void(J&)>, std::string>> cases = {
      {[](J& j) { j["batch"] = "four"; }, "training_state.batch is not an integer from 1 to 1048576 (\"four\")"},
      {[](J& j) { j.erase("step"); }, "training_state.step is not an integer"},
      {[](J& j) { j["samples_seen"] = -1; }, "training_state.samples_seen is not an integer"},
      {[](J& j) { j["elapsed_seconds"] = "long"; }, "training_state.elapsed_seconds is not a number >= 0"},
      {[](J& j) { j["schedule"]["decay"] = 2; }, "training_state.schedule.decay is not a number in (0, 1] (2)"},
      {[](J& j) { j["schedule"]["base"] = 0; }, "training_state.schedule.base is not a positive number (0)"},
      {[](J& j) { j["schedule"]["every_samples"] = 0; }, "training_state.schedule.every_samples is not an integer from 1"},
      {[](J& j) { j["schedule"] = 3; }, "training_state.schedule is not an object (3)"},
      {[](J& j) { j["weight_average"]["decay"] = 1; }, "training_state.weight_average.decay is not a number in (0, 1) (1)"},
      {[](J& j) { j["weight_average"]["warm_up"] = 1; }, "training_state.weight_average.warm_up is not true or false"},
      {[](J& j) { j["validation"][0] = {1, 2}; }, "training_state.validation is not an array of [4 numbers] rows"},
      {[](J& j) { j["loss_curve"][0][0] = -3; }, "training_state.loss_curve is not an array of [2 numbers] rows"},
      {[](J& j) { j["validation_samples"] = 0; }, "training_state.validation_samples is not an integer from 1"},
      {[](J& j) { j["log_every_steps"] = 0; }, "training_state.log_every_steps is not an integer from 1"},
      {[](J& j) { j["plot"] = "yes"; }, "training_state.plot is not true or false"},
      {[](J& j) { j["initialised_from"] = "model"; }, "training_state.initialised_from is not an object"},
  };
  for (const auto& [edit, message] : cases) {
    SCOPED_TRACE(message);
    clps::testing::expectErrorContaining([&] { parseEdited(edit); }, {"run/f.safetensors: ", message});
  }
  EXPECT_THROW(TrainingState::parse(nlohmann::json::array(), "f"), clps::Error);
}

// A key the caller replaces (clps-train: the option given) is neither used nor checked.
TEST(Checkpoint, AReplacedKeyIsNotRead) {
  train::ResumeOverrides replaced;
  replaced.lrDecay = replaced.logEvery = true;
  const TrainingState s = parseEdited(
      [](nlohmann::json& j) {
        j["schedule"]["decay"] = 2;
        j["log_every_steps"] = "often";
      },
      replaced);
  EXPECT_EQ(s.schedule.decay, train::LearningRateSchedule{}.decay);
  EXPECT_FALSE(s.logEverySteps);
  EXPECT_EQ(s.schedule.base, 2e-4);  // the parts not replaced are the file's
}

// A checkpoint from before the settings keys: the run's position only; the caller's settings stay.
TEST(Checkpoint, AnOlderCheckpointLeavesTheSettingsToTheCaller) {
  const TrainingState s = parseEdited([](nlohmann::json& j) {
    for (const char* key : {"schedule", "validation_samples", "validate_every_steps", "snapshot_every_steps",
                            "log_every_steps", "plot", "weight_average", "initialised_from", "ranks"})
      j.erase(key);
  });
  EXPECT_FALSE(s.hasSchedule);
  EXPECT_FALSE(s.validationSamples || s.validateEverySteps || s.snapshotEverySteps || s.logEverySteps);
  EXPECT_FALSE(s.weightAverage);
  EXPECT_TRUE(s.initialisedFrom.is_null());
  EXPECT_EQ(s.ranks, 1);
  EXPECT_EQ(s.step, 7);
}
