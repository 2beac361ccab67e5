// Training of the network on rendered data: the host-side scheduler. It owns the training step
// on the device (weights, gradients, optimiser state and activations stay there), the
// learning-rate schedule, the renderer's batch pipeline (host threads, overlapping the device
// work), the validation set, checkpoints, the CSV log and the curves plot.
//
// Output folder:
//   checkpoint.safetensors  weights + RMSprop state + training state, every few minutes, on stop
//   model.safetensors       weights only, the latest (with every checkpoint; what clps-infer --model reads)
//   best.safetensors        weights only, of the lowest validation error so far (model selection)
// With a weight average (TrainerOptions::weightAverageDecay), the checkpoint holds it beside the
// weights, and model, best and snapshots hold it as their weights: it is what is validated and
// shipped, while the training itself runs on the weights as RMSprop leaves them.
//   log.csv                 step, samples, elapsed_s, lr, loss, samples_per_s, val_error_deg
//   curves.png              loss and validation error (on request)
// With several ranks (TrainerOptions::communicator) only rank 0 writes the output folder, and a
// checkpoint resumes with any number of ranks that divides its batch.
// Resuming from a checkpoint continues exactly: the same schedule position, the same data stream
// (the pipeline restarts at the next batch) and the same optimiser state, so the next loss equals
// that of an uninterrupted run; a checkpoint of another data recipe is refused. The checkpoint's
// settings (TrainingState, checkpoint.hpp: schedule, validation set, intervals, plot, weight
// average) replace the options' unless TrainerOptions::resumeOverrides says otherwise. Starting from
// another model's weights (initFrom) begins a new run: step 0, a fresh optimiser state and data
// stream; the file's name, step and samples are recorded as "initialised_from".
#pragma once

#include <atomic>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "clps/nn/model_config.hpp"
#include "clps/render/pipeline.hpp"
#include "clps/runtime/context.hpp"
#include "clps/train/checkpoint.hpp"
#include "clps/train/communicator.hpp"
#include "clps/train/schedule.hpp"

namespace clps::train {

struct TrainerOptions {
  nn::ModelConfig model;
  int batch = 128;
  LearningRateSchedule schedule;
  uint64_t seed = 1;         // data stream and initial weights
  int dataThreads = 2;       // renderer threads
  int validationSamples = 512;
  int64_t validateEverySteps = 250;
  double checkpointEverySeconds = 300;
  int64_t logEverySteps = 10;
  // > 0: also keep the weights every this many steps, OUT/snapshots/step-<steps>.safetensors, for
  // choosing (or averaging) checkpoints on other data than the validation set afterwards.
  int64_t snapshotEverySteps = 0;
  // In (0, 1): keep an exponential moving average of the weights with this decay per step
  // (nn::WeightAverage; ~1 / (1 - decay) steps of memory), validate it and write it as the
  // model; 0: none. A resume keeps its checkpoint's.
  double weightAverageDecay = 0;
  // Stop conditions: the first reached ends the run (0 = not set; at least one must be set).
  int64_t maxSteps = 0, maxSamples = 0;
  double maxSeconds = 0;
  std::filesystem::path outDir;
  std::filesystem::path resumeFrom;  // a checkpoint; empty = start fresh
  std::filesystem::path initFrom;    // without resumeFrom: start from this model's weights (fine-tuning)
  ResumeOverrides resumeOverrides;   // with resumeFrom: the options that replace the checkpoint's
  bool plot = false;
  bool quiet = false;                // no progress lines (tests)
  render::PipelineConfig data;       // seed, batch and maps are set from the fields above
  // The processes that train this model together (mpirun; docs/training.md); null: this one
  // alone. Each rank computes the gradients of its slice of every batch (batch / ranks samples,
  // rank r the r-th slice), the sums over ranks update every rank's copy of the weights; rank 0
  // validates and writes the outputs. `batch` stays the global batch.
  Communicator* communicator = nullptr;
};

struct TrainerResult {
  int64_t steps = 0, samples = 0;
  double lastLoss = 0, seconds = 0;
  std::vector<double> losses;            // every step of this run, in order (the global batch's)
  std::vector<ValidationPoint> validation;  // all of them, including those before a resume (rank 0)
  bool interrupted = false;
};

class Trainer {
 public:
  Trainer(cl::Context& ctx, TrainerOptions options);
  // Trains until a stop condition or until *stop becomes true (SIGINT/SIGTERM in clps-train),
  // then writes a checkpoint and model.safetensors.
  TrainerResult run(const std::atomic<bool>* stop = nullptr);
  // The options the run trains with: the caller's, with a resume's checkpoint settings.
  const TrainerOptions& options() const { return o_; }
  // The samples seen before this run (a resume's), where the schedule starts.
  int64_t startSamples() const;

  struct Resumed;  // the checkpoint's file and state (src/train/trainer.cpp)

 private:
  cl::Context& ctx_;
  TrainerOptions o_;
  SingleProcess alone_;
  Communicator* comm_;
  std::shared_ptr<const Resumed> resumed_;
};

// Draws the loss (log scale) and validation-error curves into a PNG, written atomically.
void plotCurves(const std::filesystem::path& png, const std::vector<std::pair<int64_t, double>>& loss,
                const std::vector<ValidationPoint>& validation);

}  // namespace clps::train
