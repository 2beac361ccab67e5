// The same seed gives the same training bits (docs/training.md), also with the machine loaded:
// issue 17 found runs parting after a few hundred steps under load. The cause was in the U-Net's
// convolutions (kernels/conv2d.cl, kernels/transposed_conv2d.cl): overlapping tiles stored the
// same pixel from two work-groups with different accumulation orders, and PoCL's thread timing
// chose the survivor; tests/nn's *WhateverItsTile tests check every pixel's bits deterministically.
// CLPS_TEST_LABEL_DEVICE
#include <unistd.h>

#include <atomic>
#include <cstring>
#include <filesystem>
#include <thread>

#include "clps/nn/model_file.hpp"
#include "clps/train/trainer.hpp"
#include "support/harness.hpp"

using namespace clps;
namespace fs = std::filesystem;

namespace {

// Busy threads beside the training for as long as this lives (the load that exposed the race).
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

struct TrainedRun {
  std::vector<double> losses;
  std::vector<float> weights;
};

// The configuration: w 16, f 4, levels 2, batch 8, rendered data.
TrainedRun trainTiny(const fs::path& out) {
  train::TrainerOptions o;
  o.model.w = 16;
  o.model.f = 4;
  o.model.levels = 2;
  o.batch = 8;
  o.seed = 3;
  o.validationSamples = 8;
  o.validateEverySteps = 0;
  o.logEverySteps = 10;
  o.checkpointEverySeconds = 1e9;
  o.maxSteps = 120;
  o.quiet = true;
  o.outDir = out;
  train::Trainer trainer(clps::testing::testContext(), o);
  TrainedRun r;
  r.losses = trainer.run().losses;
  r.weights = nn::ModelFile::load(out / "model.safetensors").weights;
  return r;
}

}  // namespace

TEST(Reproducibility, SameSeedGivesTheSameBitsWithTheMachineLoaded) {
  const fs::path root = fs::temp_directory_path() / ("clps-repro-" + std::to_string(getpid()));
  fs::remove_all(root);
  TrainedRun a, b;
  {
    Load load(3);
    a = trainTiny(root / "a");
    b = trainTiny(root / "b");
  }
  ASSERT_EQ(a.losses.size(), b.losses.size());
  for (size_t i = 0; i < a.losses.size(); ++i)
    ASSERT_EQ(std::memcmp(&a.losses[i], &b.losses[i], sizeof(double)), 0)
        << "the runs part at step " << i + 1 << ": loss " << a.losses[i] << " against " << b.losses[i];
  ASSERT_EQ(a.weights.size(), b.weights.size());
  EXPECT_EQ(std::memcmp(a.weights.data(), b.weights.data(), a.weights.size() * sizeof(float)), 0) << "weights differ";
  fs::remove_all(root);
}
