// The training scheduler on a small configuration: outputs, exact resumption, interruption and
// the errors of a bad resume.
// CLPS_TEST_LABEL_DEVICE
#include <unistd.h>

#include <atomic>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <thread>

#include "clps/nn/model_file.hpp"
#include "clps/nn/weight_average.hpp"
#include "clps/train/trainer.hpp"
#include "clps/train/validation.hpp"
#include "clps/util/paths.hpp"
#include "support/errors.hpp"
#include "support/harness.hpp"
#include "support/meshes.hpp"
#include "support/ops.hpp"
#include "support/training.hpp"

using namespace clps;
namespace fs = std::filesystem;

namespace {

struct TempDir {
  fs::path path;
  explicit TempDir(const std::string& name)
      : path(fs::temp_directory_path() / ("clps-trainer-" + name + "-" + std::to_string(getpid()))) {
    fs::remove_all(path);
  }
  ~TempDir() { fs::remove_all(path); }
};

train::TrainerOptions smallOptions(const fs::path& out) { return clps::testing::smallTrainerOptions(out); }

}  // namespace

TEST(Trainer, WritesModelCheckpointLogAndPlot) {
  TempDir dir("outputs");
  auto o = smallOptions(dir.path);
  o.maxSteps = 3;
  o.plot = true;
  train::Trainer trainer(clps::testing::testContext(), o);
  const auto r = trainer.run();
  EXPECT_EQ(r.steps, 3);
  EXPECT_EQ(r.samples, 12);
  ASSERT_EQ(r.losses.size(), 3u);
  for (double l : r.losses) EXPECT_TRUE(std::isfinite(l) && l > 0);
  EXPECT_GE(r.validation.size(), 2u);  // before training, at step 2, at the end
  EXPECT_TRUE(fs::exists(dir.path / "model.safetensors"));
  EXPECT_TRUE(fs::exists(dir.path / "checkpoint.safetensors"));
  EXPECT_GT(fs::file_size(dir.path / "curves.png"), 1000u);
  std::ifstream csv(dir.path / "log.csv");
  std::string header, line;
  std::getline(csv, header);
  EXPECT_EQ(header, "step,samples,elapsed_s,lr,loss,samples_per_s,val_error_deg");
  int rows = 0;
  while (std::getline(csv, line)) ++rows;
  EXPECT_EQ(rows, 3);
  const auto model = nn::ModelFile::load(dir.path / "model.safetensors", &o.model);
  EXPECT_EQ(model.step, 3);
  EXPECT_FALSE(model.optimiserState.has_value());
  EXPECT_EQ(model.dataRecipe.at("seed"), 11);

  // best.safetensors holds the weights of the lowest validation error after training began.
  size_t best = 1;
  for (size_t i = 1; i < r.validation.size(); ++i)
    if (r.validation[i].meanAngularError < r.validation[best].meanAngularError) best = i;
  bool improved = false;
  for (size_t i = 1; i <= best; ++i) improved |= r.validation[i].meanAngularError < r.validation[0].meanAngularError;
  if (improved) {
    ASSERT_TRUE(fs::exists(dir.path / "best.safetensors"));
    EXPECT_EQ(nn::ModelFile::load(dir.path / "best.safetensors", &o.model).step, r.validation[best].step);
  }
}

TEST(Trainer, SnapshotsKeepTheWeightsOfEveryNthStep) {
  TempDir dir("snapshots");
  auto o = smallOptions(dir.path);
  o.maxSteps = 5;
  o.snapshotEverySteps = 2;
  train::Trainer trainer(clps::testing::testContext(), o);
  trainer.run();
  std::vector<std::string> names;
  for (const auto& e : paths::listFolder(dir.path / "snapshots")) names.push_back(e.filename().string());
  ASSERT_EQ(names, (std::vector<std::string>{"step-2.safetensors", "step-4.safetensors"}));
  const auto at4 = nn::ModelFile::load(dir.path / "snapshots" / "step-4.safetensors", &o.model);
  EXPECT_EQ(at4.step, 4);
  EXPECT_FALSE(at4.optimiserState.has_value());
  // Step 4's weights are not the final ones (step 5): a snapshot is not a copy of model.safetensors.
  const auto last = nn::ModelFile::load(dir.path / "model.safetensors", &o.model);
  EXPECT_EQ(last.step, 5);
  EXPECT_NE(at4.weights, last.weights);
}

TEST(Trainer, ResumingContinuesExactlyLikeAnUninterruptedRun) {
  TempDir a("resume-a"), c("resume-c");
  auto first = smallOptions(a.path);
  first.maxSteps = 3;
  train::Trainer(clps::testing::testContext(), first).run();
  // A crash after the checkpoint leaves log lines past it; the resumed run must not repeat steps.
  std::ofstream(a.path / "log.csv", std::ios::app) << "4,16,1.0,1e-3,0.5,10,\n";

  auto resumed = smallOptions(a.path);
  resumed.maxSteps = 5;
  resumed.resumeFrom = a.path / "checkpoint.safetensors";
  const auto tail = train::Trainer(clps::testing::testContext(), resumed).run();

  auto whole = smallOptions(c.path);
  whole.maxSteps = 5;
  const auto full = train::Trainer(clps::testing::testContext(), whole).run();

  ASSERT_EQ(tail.losses.size(), 2u);
  ASSERT_EQ(full.losses.size(), 5u);
  EXPECT_EQ(tail.losses[0], full.losses[3]);  // bit-identical: same weights, state, data
  EXPECT_EQ(tail.losses[1], full.losses[4]);
  EXPECT_EQ(tail.samples, full.samples);
  auto stepColumn = [](const fs::path& csvPath) {
    std::ifstream csv(csvPath);
    std::string line, steps;
    std::getline(csv, line);
    while (std::getline(csv, line)) steps += line.substr(0, line.find(',')) + " ";
    return steps;
  };
  EXPECT_EQ(stepColumn(a.path / "log.csv"), "1 2 3 4 5 ");
  EXPECT_EQ(stepColumn(a.path / "log.csv"), stepColumn(c.path / "log.csv"));
}

// A library caller resuming with the default options gets the checkpoint's settings back (the
// schedule, validation set and intervals, plot), except those it replaces; batch and seed it
// states, and another is refused.
TEST(Trainer, AResumeContinuesWithTheCheckpointsSettings) {
  TempDir dir("resume-settings");
  auto first = smallOptions(dir.path);
  first.maxSteps = 1;
  first.schedule = {2e-4, 0.5, 4, 8};
  first.validationSamples = 4;
  first.validateEverySteps = 3;
  first.logEverySteps = 2;
  first.plot = true;
  train::Trainer(clps::testing::testContext(), first).run();

  auto resumed = smallOptions(dir.path);
  resumed.maxSteps = 2;
  resumed.resumeFrom = dir.path / "checkpoint.safetensors";
  resumed.resumeOverrides.logEvery = true;  // the caller's 1 replaces the checkpoint's 2
  const train::Trainer trainer(clps::testing::testContext(), resumed);
  const auto& o = trainer.options();
  EXPECT_EQ(o.schedule.base, 2e-4);
  EXPECT_EQ(o.schedule.decay, 0.5);
  EXPECT_EQ(o.schedule.everySamples, 4);
  EXPECT_EQ(o.schedule.decayFromSamples, 8);
  EXPECT_EQ(o.validationSamples, 4);
  EXPECT_EQ(o.validateEverySteps, 3);
  EXPECT_EQ(o.logEverySteps, 1);
  EXPECT_TRUE(o.plot);
  EXPECT_EQ(trainer.startSamples(), 4);

  auto otherSeed = resumed;
  otherSeed.seed = 12;
  clps::testing::expectErrorContaining([&] { train::Trainer(clps::testing::testContext(), otherSeed); },
                                       {"checkpoint.safetensors", "batch 4 and seed 11"});
  otherSeed.resumeOverrides.seed = false;  // left to the checkpoint
  EXPECT_EQ(train::Trainer(clps::testing::testContext(), otherSeed).options().seed, 11u);
}

TEST(Trainer, AStopRequestWritesACheckpointAndTheLatestModel) {
  TempDir dir("stop");
  auto o = smallOptions(dir.path);
  o.maxSteps = 100;
  std::atomic<bool> stop{true};
  const auto r = train::Trainer(clps::testing::testContext(), o).run(&stop);
  EXPECT_TRUE(r.interrupted);
  EXPECT_TRUE(fs::exists(dir.path / "checkpoint.safetensors"));
  EXPECT_EQ(nn::ModelFile::load(dir.path / "model.safetensors", &o.model).step, 0);
}

TEST(Trainer, BadResumeAndOptionsAreClearErrors) {
  TempDir dir("bad");
  auto o = smallOptions(dir.path);
  o.maxSteps = 1;
  train::Trainer(clps::testing::testContext(), o).run();

  auto fromModel = smallOptions(dir.path);
  fromModel.maxSteps = 2;
  fromModel.resumeFrom = dir.path / "model.safetensors";  // weights only
  EXPECT_THROW(train::Trainer(clps::testing::testContext(), fromModel).run(), clps::Error);

  auto otherBatch = fromModel;
  otherBatch.resumeFrom = dir.path / "checkpoint.safetensors";
  otherBatch.batch = 8;
  EXPECT_THROW(train::Trainer(clps::testing::testContext(), otherBatch).run(), clps::Error);

  auto otherModel = fromModel;
  otherModel.resumeFrom = dir.path / "checkpoint.safetensors";
  otherModel.model.f = 8;
  EXPECT_THROW(train::Trainer(clps::testing::testContext(), otherModel).run(), clps::Error);

  // The same stream position under another recipe is other data: a resume must keep the recipe.
  auto otherRecipe = fromModel;
  otherRecipe.resumeFrom = dir.path / "checkpoint.safetensors";
  otherRecipe.data.scenes.eightBitChance = 0.2;
  try {
    train::Trainer(clps::testing::testContext(), otherRecipe).run();
    FAIL() << "no error";
  } catch (const clps::Error& e) {
    EXPECT_NE(std::string(e.what()).find("another data recipe"), std::string::npos) << e.what();
  }

  auto noStop = smallOptions(dir.path);
  EXPECT_THROW(train::Trainer(clps::testing::testContext(), noStop), clps::Error);
}

// clps-train --evaluate: a model file's validation error, recomputed from the file alone, equals
// the one the trainer recorded for it (the renderer's default data recipe, the run's seed).
TEST(Trainer, EvaluatingAModelFileReproducesItsRecordedValidationError) {
  TempDir dir("evaluate");
  auto o = smallOptions(dir.path);
  o.data = train::TrainerOptions{}.data;  // the default recipe, which validationErrorOfModel assumes
  o.seed = 5;
  o.validationSamples = 6;
  o.maxSteps = 1;
  auto& ctx = clps::testing::testContext();
  const auto r = train::Trainer(ctx, o).run();
  ASSERT_FALSE(r.validation.empty());
  const double recorded = r.validation.back().meanAngularError;
  const double again = train::validationErrorOfModel(ctx, dir.path / "model.safetensors", o.seed, o.validationSamples,
                                                     2, nn::HeatmapDecoding::CentreOfMass);
  EXPECT_NEAR(again, recorded, 1e-4);
  const double logParabola = train::validationErrorOfModel(ctx, dir.path / "model.safetensors", o.seed,
                                                           o.validationSamples, 2, nn::HeatmapDecoding::LogParabola);
  EXPECT_TRUE(std::isfinite(logParabola) && logParabola > 0 && logParabola < 180);
  // A subset of 8 lights per sample is another set (other inputs, same normals): another error.
  const double sparse = train::validationErrorOfModel(ctx, dir.path / "model.safetensors", o.seed,
                                                      o.validationSamples, 2, nn::HeatmapDecoding::CentreOfMass, 8);
  EXPECT_TRUE(std::isfinite(sparse) && sparse > 0 && sparse < 180);
  EXPECT_NE(sparse, again);
}

// --init: a new run from another run's weights: step 0, the file's weights (so the validation
// before training equals the one the first run recorded last), "initialised_from" recorded and
// kept across a resume.
TEST(Trainer, InitStartsANewRunFromAModelsWeights) {
  TempDir a("init-a"), b("init-b");
  auto first = smallOptions(a.path);
  first.maxSteps = 2;
  const auto r1 = train::Trainer(clps::testing::testContext(), first).run();

  auto tuned = smallOptions(b.path);
  tuned.maxSteps = 1;
  tuned.initFrom = a.path / "model.safetensors";
  const auto r2 = train::Trainer(clps::testing::testContext(), tuned).run();
  EXPECT_EQ(r2.steps, 1);
  ASSERT_FALSE(r2.validation.empty());
  EXPECT_EQ(r2.validation.front().step, 0);
  EXPECT_EQ(r2.validation.front().meanAngularError, r1.validation.back().meanAngularError);
  const auto check = nn::ModelFile::load(b.path / "checkpoint.safetensors", &tuned.model);
  EXPECT_EQ(check.step, 1);
  const auto& from = check.trainingState.at("initialised_from");
  EXPECT_EQ(from.at("file"), "model.safetensors");
  EXPECT_EQ(from.at("step"), 2);
  EXPECT_EQ(from.at("samples_seen"), 8);

  auto resumed = smallOptions(b.path);
  resumed.maxSteps = 2;
  resumed.resumeFrom = b.path / "checkpoint.safetensors";
  train::Trainer(clps::testing::testContext(), resumed).run();
  EXPECT_EQ(nn::ModelFile::load(b.path / "checkpoint.safetensors", &tuned.model).trainingState.at("initialised_from"), from);
}

// --weight-average: training runs on RMSprop's weights, unchanged by the average (the checkpoint's
// weights are those of a run without one, bit for bit); the model file holds the average, which
// is the reference's update of those weights (at the decay from the first step: a run from
// --init weights does not warm up);
// the recorded validation error is the average's; a resume continues the average exactly, and
// one that asks for another decay is refused.
TEST(Trainer, AWeightAverageIsWhatTheRunValidatesAndWritesAndItResumesExactly) {
  TempDir start("avg-start"), plain("avg-plain"), averaged("avg-avg"), whole("avg-whole");
  auto& ctx = clps::testing::testContext();
  auto options = [](const fs::path& out) {
    auto o = smallOptions(out);
    o.data = train::TrainerOptions{}.data;  // the default recipe, which validationErrorOfModel assumes
    o.seed = 5;
    o.validationSamples = 6;
    return o;
  };
  auto first = options(start.path);
  first.maxSteps = 1;
  train::Trainer(ctx, first).run();
  const fs::path w0File = start.path / "model.safetensors";

  auto noAverage = options(plain.path);
  noAverage.initFrom = w0File;
  noAverage.maxSteps = 2;
  noAverage.snapshotEverySteps = 1;
  train::Trainer(ctx, noAverage).run();

  auto withAverage = noAverage;
  withAverage.outDir = averaged.path;
  withAverage.snapshotEverySteps = 0;
  withAverage.weightAverageDecay = 0.5;
  const auto r = train::Trainer(ctx, withAverage).run();

  const auto check = nn::ModelFile::load(averaged.path / "checkpoint.safetensors", &withAverage.model);
  const auto w2 = nn::ModelFile::load(plain.path / "checkpoint.safetensors", &withAverage.model).weights;
  EXPECT_EQ(check.weights, w2);
  ASSERT_TRUE(check.averageWeights.has_value());
  EXPECT_EQ(check.trainingState.at("weight_average").at("decay"), 0.5);
  EXPECT_EQ(check.trainingState.at("weight_average").at("updates"), 2);
  const auto model = nn::ModelFile::load(averaged.path / "model.safetensors", &withAverage.model);
  EXPECT_FALSE(model.averageWeights.has_value());
  EXPECT_EQ(model.weights, *check.averageWeights);

  std::vector<double> expected = clps::testing::toDouble(nn::ModelFile::load(w0File, &withAverage.model).weights);
  nn::ref::weightAverageStep(
      expected, clps::testing::toDouble(nn::ModelFile::load(plain.path / "snapshots" / "step-1.safetensors").weights),
      0.5);
  nn::ref::weightAverageStep(expected, clps::testing::toDouble(w2), 0.5);
  EXPECT_EQ(check.trainingState.at("weight_average").at("warm_up"), false);
  EXPECT_TRUE(clps::testing::compareNear("averaged weights", model.weights, expected, {1e-7, 1e-5}));
  EXPECT_NE(model.weights, w2);

  ASSERT_FALSE(r.validation.empty());
  EXPECT_NEAR(train::validationErrorOfModel(ctx, averaged.path / "model.safetensors", withAverage.seed,
                                            withAverage.validationSamples, 2, nn::HeatmapDecoding::CentreOfMass),
              r.validation.back().meanAngularError, 1e-4);

  auto otherDecay = withAverage;
  otherDecay.maxSteps = 3;
  otherDecay.initFrom.clear();
  otherDecay.resumeFrom = averaged.path / "checkpoint.safetensors";
  otherDecay.weightAverageDecay = 0.9;
  try {
    train::Trainer(ctx, otherDecay).run();
    FAIL() << "no error";
  } catch (const clps::Error& e) {
    EXPECT_NE(std::string(e.what()).find("weight average of decay 0.5"), std::string::npos) << e.what();
  }
  auto resumed = otherDecay;
  resumed.weightAverageDecay = 0.5;
  const auto tail = train::Trainer(ctx, resumed).run();
  auto uninterrupted = withAverage;
  uninterrupted.outDir = whole.path;
  uninterrupted.maxSteps = 3;
  const auto full = train::Trainer(ctx, uninterrupted).run();
  ASSERT_EQ(tail.losses.size(), 1u);
  EXPECT_EQ(tail.losses[0], full.losses[2]);
  EXPECT_EQ(nn::ModelFile::load(averaged.path / "model.safetensors", &withAverage.model).weights,
            nn::ModelFile::load(whole.path / "model.safetensors", &withAverage.model).weights);
}

namespace {

// Busy threads beside the training for as long as this lives (the load that exposed a race between overlapping tiles).
class Load {
 public:
  explicit Load(int threads) {
    for (int t = 0; t < threads; ++t)
      threads_.emplace_back([this] {
        volatile double x = 0;
        while (!stop_.load(std::memory_order_relaxed)) x = x + 1;
      });
  }
  ~Load() {
    stop_ = true;
    for (auto& t : threads_) t.join();
  }

 private:
  std::atomic<bool> stop_{false};
  std::vector<std::thread> threads_;
};

}  // namespace

// The same seed gives the same training bits (docs/training.md), also with the machine loaded:
// runs of w 16, f 4, levels 2, batch 8 once parted after a few hundred steps under
// load. The cause was in the U-Net's convolutions (kernels/conv2d.cl, transposed_conv2d.cl):
// overlapping tiles stored the same pixel from two work-groups with different accumulation
// orders, and PoCL's thread timing chose the survivor (tests/nn's *WhateverItsTile tests check
// every pixel's bits deterministically; this one can only catch the race when it happens).
TEST(Trainer, SameSeedGivesTheSameBitsWithTheMachineLoaded) {
  TempDir dir("repro");
  auto run = [&](const std::string& name, std::vector<float>& weights) {
    auto o = smallOptions(dir.path / name);
    o.model.levels = 2;
    o.batch = 8;
    o.validateEverySteps = 0;
    o.maxSteps = 120;
    train::Trainer trainer(clps::testing::testContext(), o);
    const auto losses = trainer.run().losses;
    weights = nn::ModelFile::load(dir.path / name / "model.safetensors").weights;
    return losses;
  };
  std::vector<float> wa, wb;
  std::vector<double> la, lb;
  {
    Load load(3);
    la = run("a", wa);
    lb = run("b", wb);
  }
  ASSERT_EQ(la.size(), lb.size());
  for (size_t i = 0; i < la.size(); ++i)
    ASSERT_EQ(std::memcmp(&la[i], &lb[i], sizeof(double)), 0)
        << "the runs part at step " << i + 1 << ": loss " << la[i] << " against " << lb[i];
  ASSERT_EQ(wa.size(), wb.size());
  EXPECT_EQ(std::memcmp(wa.data(), wb.data(), wa.size() * sizeof(float)), 0) << "weights differ";
}

TEST(Trainer, MeshScenesTrainAndResumeExactly) {
  TempDir a("mesh-a"), c("mesh-c"), meshes("mesh-files");
  fs::create_directories(meshes.path);
  std::ofstream(meshes.path / "octahedron.obj") << clps::testing::octahedronObj();
  auto withMeshes = [&](const fs::path& out, int steps) {
    auto o = smallOptions(out);
    o.maxSteps = steps;
    o.data.meshes = std::make_shared<const render::MeshLibrary>(render::MeshLibrary::load({meshes.path}));
    o.data.meshSources = {meshes.path.string()};
    o.data.meshShare = 0.5;
    o.data.meshScenes.gridSize = o.data.scenes.gridSize;
    o.data.meshScenes.tracing.pathsPerPixel = 1;
    o.data.meshSamplesPerScene = 8;
    o.data.meshLanes = 2;
    return o;
  };
  train::Trainer(clps::testing::testContext(), withMeshes(a.path, 2)).run();
  auto resumed = withMeshes(a.path, 4);
  resumed.resumeFrom = a.path / "checkpoint.safetensors";
  const auto tail = train::Trainer(clps::testing::testContext(), resumed).run();
  const auto full = train::Trainer(clps::testing::testContext(), withMeshes(c.path, 4)).run();
  ASSERT_EQ(tail.losses.size(), 2u);
  ASSERT_EQ(full.losses.size(), 4u);
  EXPECT_EQ(tail.losses[0], full.losses[2]);  // bit-identical: the pooled scenes are rendered again alike
  EXPECT_EQ(tail.losses[1], full.losses[3]);
  const auto model = nn::ModelFile::load(c.path / "model.safetensors");
  EXPECT_EQ(model.dataRecipe.at("mesh_names"), nlohmann::json({"octahedron.obj"}));
  EXPECT_EQ(model.dataRecipe.at("mesh_share"), 0.5);
}
