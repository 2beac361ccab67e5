// Data-parallel training over MPI, run by ctest as `mpirun -np 2` (tests/CMakeLists.txt): two
// ranks training with a global batch B match one process at batch B (loss per step, weights),
// checkpoints resume from 2 ranks with 1 and from 1 with 2 and continue the same run, a stop
// request on one rank stops both with a checkpoint, a rank whose step fails stops both with the
// checkpoint of the last good step, and a batch the ranks do not divide is refused.
// CLPS_TEST_LABEL_DEVICE
#include <gtest/gtest.h>
#include <unistd.h>

#include <atomic>
#include <cmath>
#include <filesystem>

#include "clps/nn/model_file.hpp"
#include "clps/train/mpi_world.hpp"
#include "clps/train/trainer.hpp"
#include "support/harness.hpp"
#include "support/training.hpp"

using namespace clps;
namespace fs = std::filesystem;

namespace {

train::MpiWorld* gWorld = nullptr;

// A folder every rank names alike (rank 0's process id, shared through a sum), removed by rank 0.
struct SharedDir {
  fs::path path;
  explicit SharedDir(const std::string& name) {
    std::vector<float> id{gWorld->root() ? static_cast<float>(getpid()) : 0.0f};
    gWorld->sumInRankOrder(id);
    path = fs::temp_directory_path() / ("clps-mpi-" + name + "-" + std::to_string(static_cast<long>(id[0])));
    if (gWorld->root()) fs::remove_all(path);
    gWorld->barrier();
  }
  ~SharedDir() {
    gWorld->barrier();
    if (gWorld->root()) fs::remove_all(path);
  }
};

train::TrainerOptions smallOptions(const fs::path& out, train::Communicator* comm) {
  train::TrainerOptions o = clps::testing::smallTrainerOptions(out);
  o.dataThreads = 1;
  o.validateEverySteps = 0;
  o.communicator = comm;
  return o;
}

train::TrainerResult train2(train::TrainerOptions o) { return train::Trainer(clps::testing::testContext(), o).run(); }

// Rank 0 alone (the other rank waits): the one-process run to compare with.
train::TrainerResult alone(train::TrainerOptions o) {
  train::TrainerResult r;
  o.communicator = nullptr;
  if (gWorld->root()) r = train::Trainer(clps::testing::testContext(), o).run();
  gWorld->barrier();
  return r;
}

void expectSameLosses(const std::vector<double>& a, const std::vector<double>& b, const std::string& what) {
  ASSERT_EQ(a.size(), b.size()) << what;
  for (size_t i = 0; i < a.size(); ++i)
    EXPECT_NEAR(a[i], b[i], 1e-5 * std::abs(b[i])) << what << ", step " << i + 1;
}

void expectSameWeights(const fs::path& a, const fs::path& b, const nn::ModelConfig& config) {
  const auto x = nn::ModelFile::load(a, &config).weights, y = nn::ModelFile::load(b, &config).weights;
  EXPECT_TRUE(clps::testing::compareNear("weights of " + a.string(), x, std::vector<double>(y.begin(), y.end()),
                                   clps::testing::kBackwardTol));
}

// Once every rank is there: the checkpoint rank 0 wrote in `dir` is of step `step`.
void expectCheckpointOfStep(const fs::path& dir, const nn::ModelConfig& model, int step) {
  gWorld->barrier();
  if (gWorld->root()) {
    EXPECT_EQ(nn::ModelFile::load(dir / "checkpoint.safetensors", &model).step, step);
  }
}

}  // namespace

TEST(MpiTraining, TwoRanksMatchOneProcessAtTheSameGlobalBatch) {
  ASSERT_EQ(gWorld->size(), 2) << "run under mpirun -np 2";
  SharedDir two("two"), one("one");
  auto o = smallOptions(two.path, gWorld);
  o.maxSteps = 4;
  const auto r2 = train2(o);
  EXPECT_EQ(r2.steps, 4);
  EXPECT_EQ(r2.samples, 16);  // the global batch's samples
  auto single = smallOptions(one.path, nullptr);
  single.maxSteps = 4;
  const auto r1 = alone(single);
  if (!gWorld->root()) return;
  expectSameLosses(r2.losses, r1.losses, "2 ranks vs 1 process");
  // The losses move: a bug that left the weights alone would not pass as "the same".
  EXPECT_NE(r2.losses.front(), r2.losses.back());
  expectSameWeights(two.path / "model.safetensors", one.path / "model.safetensors", o.model);
  EXPECT_EQ(nn::ModelFile::load(two.path / "checkpoint.safetensors", &o.model).trainingState.at("ranks"), 2);
}

// With a weight average: rank 0 keeps it, and the checkpoint's carries over to any rank count
// (model.safetensors holds the average, compared below).
TEST(MpiTraining, CheckpointsResumeFromTwoRanksWithOneAndFromOneWithTwo) {
  SharedDir ref("ref"), a("a"), b("b");
  auto options = [](const fs::path& out, train::Communicator* comm) {
    auto o = smallOptions(out, comm);
    o.weightAverageDecay = 0.9;
    return o;
  };
  auto reference = options(ref.path, nullptr);
  reference.maxSteps = 4;
  const auto full = alone(reference);

  // 2 steps with `first` (gWorld: both ranks; nullptr: 1 process), then resumed from that
  // checkpoint to step 4 with `then`.
  auto stopAndResume = [&](const fs::path& dir, train::Communicator* first, train::Communicator* then) {
    auto run = [](const train::TrainerOptions& o) { return o.communicator ? train2(o) : alone(o); };
    auto o = options(dir, first);
    o.maxSteps = 2;
    run(o);
    o = options(dir, then);
    o.maxSteps = 4;
    o.resumeFrom = dir / "checkpoint.safetensors";
    return run(o);
  };
  const auto r21 = stopAndResume(a.path, gWorld, nullptr);
  const auto r12 = stopAndResume(b.path, nullptr, gWorld);
  EXPECT_EQ(r12.steps, 4);
  if (!gWorld->root()) return;
  const std::vector<double> last2(full.losses.begin() + 2, full.losses.end());
  expectSameLosses(r21.losses, last2, "resumed 2 -> 1");
  expectSameLosses(r12.losses, last2, "resumed 1 -> 2");
  expectSameWeights(a.path / "model.safetensors", ref.path / "model.safetensors", reference.model);
  expectSameWeights(b.path / "model.safetensors", ref.path / "model.safetensors", reference.model);
}

TEST(MpiTraining, AStopRequestOnOneRankStopsBothWithACheckpoint) {
  SharedDir dir("stop");
  auto o = smallOptions(dir.path, gWorld);
  o.maxSteps = 100;
  std::atomic<bool> stop{!gWorld->root()};  // only rank 1 is told (as by a signal to that process)
  const auto r = train::Trainer(clps::testing::testContext(), o).run(&stop);
  EXPECT_TRUE(r.interrupted);
  EXPECT_EQ(r.steps, 0);
  expectCheckpointOfStep(dir.path, o.model, 0);
}

TEST(MpiTraining, AFailingRankStopsEveryRankAfterTheLastGoodStep) {
  SharedDir dir("fail");
  auto o = smallOptions(dir.path, gWorld);
  o.maxSteps = 3;
  // Rank 1's renderer gets scenes too large for its radiosity grid (260^2 points at stride 1,
  // more than the 65535 it indexes): its first step fails in its data pipeline, a real error of a
  // real component.
  if (!gWorld->root()) {
    o.data.scenes.gridSize = 260;
    o.data.scenes.render.coarseStride = 1;
  }
  try {
    train::Trainer(clps::testing::testContext(), o).run();
    ADD_FAILURE() << "no error";
  } catch (const train::StoppedTogether& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find(gWorld->root() ? "another rank failed at step 1" : "rank 1 of 2"), std::string::npos) << what;
    if (gWorld->root()) {
      EXPECT_NE(what.find("checkpoint of step 0"), std::string::npos) << what;
    }
  }
  expectCheckpointOfStep(dir.path, o.model, 0);
}

TEST(MpiTraining, ABatchTheRanksDoNotDivideIsAClearErrorAndWritesNothing) {
  SharedDir dir("batch");
  auto o = smallOptions(dir.path, gWorld);
  o.maxSteps = 1;
  o.batch = 3;
  try {
    train::Trainer(clps::testing::testContext(), o);
    ADD_FAILURE() << "no error";
  } catch (const clps::Error& e) {
    EXPECT_NE(std::string(e.what()).find("--batch 3 is not divisible by the 2 ranks"), std::string::npos) << e.what();
  }
  EXPECT_FALSE(fs::exists(dir.path));
  // A checkpoint of batch 3 (one process wrote it; a resume takes the batch from it) cannot be
  // resumed by 2 ranks: the error names the file, and the run's folder is left as it was.
  gWorld->barrier();  // both ranks have looked before rank 0 writes there
  alone(o);
  const fs::path checkpoint = dir.path / "checkpoint.safetensors";
  const auto before = fs::last_write_time(checkpoint);
  o.resumeFrom = checkpoint;
  o.maxSteps = 2;
  try {
    train::Trainer(clps::testing::testContext(), o);
    ADD_FAILURE() << "no error";
  } catch (const clps::Error& e) {
    EXPECT_NE(std::string(e.what()).find(checkpoint.string()), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("its batch 3 is not divisible"), std::string::npos) << e.what();
  }
  EXPECT_EQ(fs::last_write_time(checkpoint), before);
}

int main(int argc, char** argv) {
  train::MpiWorld world(&argc, &argv);
  world.shareCpuCores();
  gWorld = &world;
  ::testing::InitGoogleTest(&argc, argv);
  return RUN_ALL_TESTS();
}
