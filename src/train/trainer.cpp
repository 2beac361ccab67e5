#include "clps/train/trainer.hpp"
#include "clps/train/recipe.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <chrono>
#include <cstdio>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <optional>
#include <sstream>

#include "clps/nn/model_file.hpp"
#include "clps/nn/training_step.hpp"
#include "clps/nn/weight_average.hpp"
#include "clps/runtime/error.hpp"
#include "clps/train/validation.hpp"
#include "clps/util/atomic_file.hpp"
#include "clps/util/paths.hpp"

namespace clps::train {
namespace {

using Clock = std::chrono::steady_clock;

std::string hms(double seconds) {
  const long s = static_cast<long>(seconds);
  char buf[32];
  std::snprintf(buf, sizeof buf, "%02ld:%02ld:%02ld", s / 3600, (s / 60) % 60, s % 60);
  return buf;
}

// Keep the plotted loss curve bounded: when it grows past `limit` points, drop every other one.
void appendBounded(std::vector<std::pair<int64_t, double>>& curve, int64_t step, double loss, size_t limit = 4000) {
  curve.emplace_back(step, loss);
  if (curve.size() > limit) {
    std::vector<std::pair<int64_t, double>> half;
    for (size_t i = 0; i < curve.size(); i += 2) half.push_back(curve[i]);
    curve.swap(half);
  }
}

// The checkpoint a run resumes from, loaded once: its file and its training state.
}  // namespace
struct Trainer::Resumed {
  nn::ModelFile file;
  TrainingState state;
};
namespace {

// A checkpoint's settings in place of the options' (those `o.resumeOverrides` keeps excepted),
// after checking that it continues this run's data stream exactly.
void resumeOptions(TrainerOptions& o, const nn::ModelFile& m, const TrainingState& st) {
  const std::string from = o.resumeFrom.string();
  const ResumeOverrides& keep = o.resumeOverrides;
  if (!keep.batch) o.batch = st.batch;
  if (!keep.seed) o.seed = st.seed;
  if (st.batch != o.batch || st.seed != o.seed)
    throw clps::Error("cannot resume from " + from + ": it was trained with batch " + std::to_string(st.batch) +
                      " and seed " + std::to_string(st.seed) +
                      "; resume with the same values so the data stream continues exactly");
  if (st.hasSchedule) {
    if (!keep.lrBase) o.schedule.base = st.schedule.base;
    if (!keep.lrDecay) o.schedule.decay = st.schedule.decay;
    if (!keep.lrEvery) o.schedule.everySamples = st.schedule.everySamples;
    if (!keep.lrDecayFrom && st.hasDecayFrom) o.schedule.decayFromSamples = st.schedule.decayFromSamples;
  }
  // The settings that decide what the run computes besides the step itself: a resume validates
  // on the same set, at the same steps, and logs and snapshots as before.
  if (st.validationSamples) {
    if (keep.validationSamples && o.validationSamples != *st.validationSamples)
      throw clps::Error("--validation-samples " + std::to_string(o.validationSamples) + " differs from the checkpoint's " +
                        std::to_string(*st.validationSamples) + " (" + from + ")");
    o.validationSamples = *st.validationSamples;
  }
  if (st.validateEverySteps) o.validateEverySteps = *st.validateEverySteps;
  if (st.snapshotEverySteps) o.snapshotEverySteps = *st.snapshotEverySteps;
  if (st.logEverySteps) o.logEverySteps = *st.logEverySteps;
  o.plot = o.plot || st.plot;
  const double decay = st.weightAverage ? st.weightAverage->decay : 0.0;
  if (!keep.weightAverage) o.weightAverageDecay = decay;
  // The weight average is part of what the run writes: resuming keeps it, and its decay.
  if (decay != o.weightAverageDecay)
    throw clps::Error("cannot resume from " + from + ": it was trained " +
                      (decay > 0 ? "with a weight average of decay " + std::to_string(decay) : std::string("without a weight average")) +
                      ", this run asks for " +
                      (o.weightAverageDecay > 0 ? "decay " + std::to_string(o.weightAverageDecay) : std::string("none")) +
                      "; resume with the checkpoint's, or start a new run from its weights with --init");
  if (decay > 0 && !m.averageWeights)
    throw clps::Error("cannot resume from " + from + ": its weight average is missing (no average/ tensors)");
}

// That the checkpoint's data are this run's: the source (objects on disk or rendered scenes) and
// the recipe are part of the stream; the same stream position under another recipe is other data.
void checkResumedData(const TrainerOptions& o, const nn::ModelFile& m) {
  const std::string from = o.resumeFrom.string();
  const bool wasCaptured = m.dataRecipe.contains("objects");
  if (wasCaptured != static_cast<bool>(o.data.captured) ||
      (wasCaptured && m.dataRecipe["objects"].get<std::vector<std::string>>() != o.data.captured->names()))
    throw clps::Error("the training data differ from the checkpoint's (" + from + ": " +
                      (wasCaptured ? "objects " + m.dataRecipe["objects"].dump() : std::string("rendered scenes")) +
                      "); resume with the same --data");
  const nlohmann::json recipe = dataRecipe(o.data);
  if (m.dataRecipe != recipe)
    throw clps::Error("cannot resume from " + from + ": it was trained on another data recipe (the file's: " +
                      m.dataRecipe.dump() + "; this run's: " + recipe.dump() +
                      "); start a new run from its weights with --init");
}

// The run's starting point: a checkpoint (--resume), another model's weights (--init: a fresh
// optimiser state and data stream), or Glorot-uniform weights; loaded into `step`, and into
// `average` when this rank keeps one (rank 0 of a run with a weight average: only it validates
// and writes files). A new average starts at the starting weights, warming up only from
// Glorot-uniform ones (a trained model's weights are worth keeping in it at once).
TrainingState startingState(cl::Context& ctx, const TrainerOptions& o, const Trainer::Resumed* resumed, bool root,
                            nn::TrainingStep& step, std::optional<nn::WeightAverage>& average) {
  const bool keepsAverage = o.weightAverageDecay > 0 && root;
  const size_t count = step.net().deviceParameterCount();
  if (resumed) {
    const nn::ModelFile& m = resumed->file;
    step.net().setWeights(m.weights);
    step.optimiser().meanSquare().write(step.net().deviceFromDense(*m.optimiserState));
    if (keepsAverage) {
      average.emplace(ctx, count, o.weightAverageDecay, resumed->state.weightAverage->warmsUp);
      average->restore(step.net().deviceFromDense(*m.averageWeights), resumed->state.weightAverage->updates);
    }
    return resumed->state;
  }
  TrainingState r;
  if (!o.initFrom.empty()) {
    const auto m = nn::ModelFile::load(o.initFrom, &o.model);
    step.net().setWeights(m.weights);
    r.initialisedFrom = {{"file", o.initFrom.filename().string()}, {"step", m.step}, {"samples_seen", m.samplesSeen}};
  } else {
    step.net().setWeights(nn::glorotUniformInit(o.model, o.seed));
  }
  if (keepsAverage) {
    average.emplace(ctx, count, o.weightAverageDecay, o.initFrom.empty());
    average->startFrom(step.net().deviceWeights());
  }
  return r;
}

// FNV-1a of the weights' bytes: ranks that applied the same sums hold the same bytes.
uint64_t weightsHash(const std::vector<float>& w) {
  uint64_t h = 1469598103934665603ull;
  const auto* p = reinterpret_cast<const unsigned char*>(w.data());
  for (size_t i = 0; i < w.size() * sizeof(float); ++i) h = (h ^ p[i]) * 1099511628211ull;
  return h;
}

const char* kCsvHeader = "step,samples,elapsed_s,lr,loss,samples_per_s,val_error_deg\n";

// log.csv, appended to on a resume. The log keeps the lines up to the checkpoint's step: after a
// crash it may run past it, and the resumed run writes those steps again. (A log from another
// folder is not carried over.)
std::ofstream openLog(const std::filesystem::path& csvPath, bool resuming, int64_t steps) {
  if (resuming) {
    std::ifstream old(csvPath);
    std::string kept = kCsvHeader, line;
    while (std::getline(old, line))
      if (!line.empty() && std::isdigit(static_cast<unsigned char>(line[0])) && std::stoll(line) <= steps)
        kept += line + "\n";
    writeFileAtomically(csvPath, kept);
  }
  std::ofstream csv(csvPath, resuming ? std::ios::app : std::ios::trunc);
  if (!csv) throw clps::Error("cannot write " + csvPath.string());
  if (!resuming) csv << kCsvHeader;
  return csv;
}

// The checkpoint of the run now: the training weights, the optimiser state, the weight average
// (when the run keeps one) and the training state a resume continues from.
nn::ModelFile checkpointOf(const TrainerOptions& o, nn::TrainingStep& step, nn::WeightAverage* average,
                           TrainingState st, int64_t nextBatch, double elapsed) {
  nn::ModelFile m;
  m.config = o.model;
  m.weights = step.net().weights();
  m.optimiserState = step.net().denseFromDevice(step.optimiser().meanSquare().readAll<float>());
  if (average) m.averageWeights = step.net().denseFromDevice(average->average().readAll<float>());
  m.step = st.step;
  m.samplesSeen = st.samples;
  m.dataRecipe = dataRecipe(o.data);
  st.nextBatch = nextBatch;
  st.elapsedSeconds = elapsed;
  st.batch = o.batch;
  st.ranks = o.communicator ? o.communicator->size() : 1;
  st.seed = o.seed;
  st.schedule = o.schedule;
  st.validationSamples = o.validationSamples;
  st.validateEverySteps = o.validateEverySteps;
  st.snapshotEverySteps = o.snapshotEverySteps;
  st.logEverySteps = o.logEverySteps;
  st.plot = o.plot;
  st.weightAverage.reset();
  if (average) st.weightAverage = WeightAverageState{average->decay(), average->updates(), average->warmsUp()};
  m.trainingState = st.toJson();
  return m;
}

// A checkpoint as the model file the run writes (model.safetensors, snapshots, best): its weights
// are the average when the run keeps one, without the state only a resume needs.
nn::ModelFile modelOf(nn::ModelFile checkpoint) {
  if (checkpoint.averageWeights) checkpoint.weights = std::move(*checkpoint.averageWeights);
  checkpoint.averageWeights.reset();
  checkpoint.optimiserState.reset();
  return checkpoint;
}

// The steps since the last log row.
struct LogWindow {
  Clock::time_point start = Clock::now();
  int64_t samples = 0;
  double loss = 0;
  int steps = 0;
};

// The progress line on stderr: rate, loss, learning rate, last validation, time, estimate left.
std::string progressLine(const TrainerOptions& o, const TrainingState& r, double rate, double meanLoss, double lr,
                         double elapsed, int64_t firstStep) {
  std::ostringstream line;
  line << "step " << r.step << " | " << r.samples << " samples | " << std::fixed << std::setprecision(1) << rate
       << " samples/s | loss " << std::setprecision(5) << meanLoss << " | lr " << std::scientific
       << std::setprecision(2) << lr << std::fixed;
  if (!r.validation.empty())
    line << " | val " << std::setprecision(2) << r.validation.back().meanAngularError << " deg (step "
         << r.validation.back().step << ")";
  line << " | " << hms(elapsed) << " elapsed";
  double left = -1;
  const double perStep = (elapsed - r.elapsedSeconds) / std::max<int64_t>(1, r.step - firstStep);
  if (o.maxSteps > 0) left = (o.maxSteps - r.step) * perStep;
  if (o.maxSamples > 0) left = std::max(left, (o.maxSamples - r.samples) / double(o.batch) * perStep);
  if (o.maxSeconds > 0) left = left < 0 ? o.maxSeconds - elapsed : std::min(left, o.maxSeconds - elapsed);
  if (left >= 0) line << ", ~" << hms(left) << " left";
  return line.str();
}


// One run of Trainer::run: the device step, the data stream, rank 0's validation set and log, and
// the run's state, with the run's loop in until() and each of its parts named below.
class TrainingRun {
 public:
  TrainingRun(cl::Context& ctx, const TrainerOptions& o, const Trainer::Resumed* resumed, Communicator& comm)
      : ctx_(ctx),
        o_(o),
        comm_(comm),
        root_(comm.root()),
        quiet_(o.quiet || !comm.root()),
        checkpointPath_(outputFolder(o, comm.root()) / "checkpoint.safetensors"),
        step_(ctx, o.model, o.data.sliceSize),
        r_(startingState(ctx, o, resumed, root_, step_, average_)),
        pipeline_(o.data, r_.nextBatch),
        input_(ctx, step_.net().inputCount() * sizeof(float)),
        normals_(ctx, static_cast<size_t>(o.data.sliceSize) * 3 * sizeof(float)),
        params_(step_.net().deviceParameterCount()) {
    if (root_) {
      validation_.emplace(render::PipelineConfig::withMeshValidation(validationConfig(o.seed, o.data.maps, o.dataThreads), o.data),
                          o.validationSamples);
      csv_ = openLog(o.outDir / "log.csv", !o.resumeFrom.empty(), r_.step);
    }
    firstStep_ = r_.step;
    start_ = Clock::now();
  }

  // Trains until a stop condition, a stop request or a failure, then validates and checkpoints.
  TrainerResult until(const std::atomic<bool>* stop) {
    if (root_ && r_.validation.empty()) {
      const double err = validate();
      if (!quiet_)
        std::cerr << "validation before training: " << std::fixed << std::setprecision(2) << err
                  << " deg mean angular error on " << validation_->size() << " samples\n";
    }
    TrainerResult result;
    lastCheckpoint_ = lastLine_ = Clock::now();
    window_ = LogWindow{};
    while (!done()) {
      const unsigned flags = agreedFlags(stop);
      if (flags & kCheckpointDue) {
        checkpoint();
        lastCheckpoint_ = Clock::now();
      }
      if (flags & kStop) {
        result.interrupted = true;
        break;
      }
      if (flags & kTimeUp) break;
      const double lr = o_.schedule.at(r_.samples);
      const double loss = stepOfAllRanks(lr);
      if (!std::isfinite(loss))
        throw StoppedTogether("training diverged: the loss is " + std::to_string(loss) + " at step " +
                              std::to_string(r_.step + 1));
      if (average_) average_->update(step_.net().deviceWeights());
      ++r_.step;
      r_.samples += o_.batch;
      result.losses.push_back(loss);
      result.lastLoss = loss;
      window_.loss += loss, ++window_.steps, window_.samples += o_.batch;
      validateAndLog(lr);
    }
    return finish(result);
  }

 private:
  static constexpr unsigned kStop = 1, kTimeUp = 2, kCheckpointDue = 4;

  static std::filesystem::path outputFolder(const TrainerOptions& o, bool root) {
    if (root) {
      std::error_code ec;
      std::filesystem::create_directories(o.outDir, ec);
      if (ec) throw clps::Error("cannot create the output folder " + o.outDir.string() + ": " + ec.message());
    }
    return o.outDir;
  }

  double elapsed() const { return r_.elapsedSeconds + std::chrono::duration<double>(Clock::now() - start_).count(); }

  // Steps and samples are the same on every rank; time and signals are agreed on in agreedFlags.
  bool done() const {
    return (o_.maxSteps > 0 && r_.step >= o_.maxSteps) || (o_.maxSamples > 0 && r_.samples >= o_.maxSamples);
  }

  // Every rank stops, or checkpoints, at the same step: the flags are OR-ed over the ranks.
  unsigned agreedFlags(const std::atomic<bool>* stop) {
    unsigned flags = (stop && stop->load() ? kStop : 0) | (o_.maxSeconds > 0 && elapsed() >= o_.maxSeconds ? kTimeUp : 0);
    if (root_ && std::chrono::duration<double>(Clock::now() - lastCheckpoint_).count() >= o_.checkpointEverySeconds)
      flags |= kCheckpointDue;
    return comm_.orAll(flags);
  }

  nn::ModelFile checkpointNow() {
    return checkpointOf(o_, step_, average_ ? &*average_ : nullptr, r_, pipeline_.nextBatchIndex(), elapsed());
  }
  void saveModel(const std::filesystem::path& path) { modelOf(checkpointNow()).save(path); }

  // best.safetensors: the weights of the lowest validation error so far (model selection on the
  // synthetic validation set; after a resume, "so far" includes the history before it).
  double validate() {
    const double err = validationError();
    bool best = true;
    for (const auto& v : r_.validation) best &= err < v.meanAngularError;
    r_.validation.push_back({r_.step, r_.samples, elapsed(), err});
    if (best && r_.step > 0) saveModel(o_.outDir / "best.safetensors");
    return err;
  }

  // The validation error of the weights the run writes as its model: the average when it keeps
  // one, swapped into the network for the pass (and the training weights back after it).
  double validationError() {
    if (!average_) return validation_->meanAngularError(ctx_, step_.net());
    cl::Buffer& weights = step_.net().deviceWeights();
    const size_t bytes = weights.bytes();
    if (!trainingWeights_) trainingWeights_ = cl::Buffer(ctx_, bytes);
    trainingWeights_.copyFrom(weights, bytes);
    weights.copyFrom(average_->average(), bytes);
    double err = 0;
    try {
      err = validation_->meanAngularError(ctx_, step_.net());
    } catch (...) {
      weights.copyFrom(trainingWeights_, bytes);
      throw;
    }
    weights.copyFrom(trainingWeights_, bytes);
    return err;
  }

  void saveSnapshot() {
    const auto folder = o_.outDir / "snapshots";
    paths::createFolders(folder);
    saveModel(folder / ("step-" + std::to_string(r_.step) + ".safetensors"));
  }

  // Every checkpoint also refreshes model.safetensors (the latest weights, what clps-infer reads)
  // and, on request, the curves.
  void saveAll() {
    nn::ModelFile checkpoint = checkpointNow();
    checkpoint.save(checkpointPath_);
    modelOf(std::move(checkpoint)).save(o_.outDir / "model.safetensors");
    if (o_.plot) plotCurves(o_.outDir / "curves.png", r_.lossCurve, r_.validation);
  }

  // A checkpoint of several ranks: first that they all hold the same weights (the same sums,
  // applied in the same order, must give the same bytes; anything else is a bug to stop at).
  void checkpoint() {
    if (comm_.size() > 1 && !comm_.sameOnAll(weightsHash(step_.net().weights())))
      throw StoppedTogether("the ranks' weights differ at step " + std::to_string(r_.step) +
                            " (they must stay identical); no checkpoint written");
    if (root_) saveAll();
  }

  void uploadNextBatch() {
    pipeline_.next(batch_);
    input_.write(batch_.maps);
    normals_.write(batch_.normals);
  }

  // One step of every rank: its slice's gradients, summed over the ranks in rank order with the
  // slices' losses and a failure flag appended; each slice's loss and gradient are normalised by
  // the slice, so the sums divided by the ranks are those of the global batch. A rank whose step
  // fails joins the sum with its flag set, and no rank applies it: every rank stops after the
  // last good step (rank 0 writes its checkpoint) instead of waiting for the failed one.
  double stepOfAllRanks(double lr) {
    if (comm_.size() == 1) {
      uploadNextBatch();
      step_.run(input_, normals_, static_cast<float>(lr));
      return step_.lastLoss();
    }
    sums_.resize(params_ + 2);
    std::string failure;
    try {
      uploadNextBatch();
      step_.computeGradients(input_, normals_);
      step_.net().deviceGradients().read(sums_.data(), params_ * sizeof(float));
      sums_[params_] = step_.lastLoss();
      sums_[params_ + 1] = 0;
    } catch (const std::exception& e) {
      failure = e.what();
      std::fill(sums_.begin(), sums_.end(), 0.0f);
      sums_[params_ + 1] = 1;
    }
    comm_.sumInRankOrder(sums_);
    if (sums_[params_ + 1] > 0) stopAfterFailure(failure);
    const float ranks = static_cast<float>(comm_.size());
    for (size_t i = 0; i < params_; ++i) sums_[i] /= ranks;
    step_.net().deviceGradients().write(sums_.data(), params_ * sizeof(float));
    step_.applyGradients(static_cast<float>(lr));
    return sums_[params_] / ranks;
  }

  // Some rank's step failed (this one's when `failure` is not empty): rank 0 writes the checkpoint
  // of the last good step, and every rank stops with a message saying which.
  [[noreturn]] void stopAfterFailure(const std::string& failure) {
    const std::string at = " at step " + std::to_string(r_.step + 1);
    std::string saved;
    if (root_) try {
        saveAll();
        saved = "; checkpoint of step " + std::to_string(r_.step) + ": " + checkpointPath_.string();
      } catch (const std::exception& e) {
        saved = std::string("; no new checkpoint (") + e.what() + ")";
      }
    throw StoppedTogether("rank " + std::to_string(comm_.rank()) + " of " + std::to_string(comm_.size()) + ": " +
                          (failure.empty() ? "stopped: another rank failed" + at + " (its message says why)"
                                           : failure + at + "; every rank stopped") +
                          saved);
  }

  // After a step: validation when due, a log row every logEverySteps (and with each validation),
  // a progress line at most every 5 s. Rank 0 only.
  void validateAndLog(double lr) {
    if (!root_) return;
    if (o_.snapshotEverySteps > 0 && r_.step % o_.snapshotEverySteps == 0) saveSnapshot();
    const bool validateNow = o_.validateEverySteps > 0 && r_.step % o_.validateEverySteps == 0;
    const double valErr = validateNow ? validate() : -1;
    if (r_.step % o_.logEverySteps != 0 && !validateNow) return;
    const double rate = window_.samples / std::chrono::duration<double>(Clock::now() - window_.start).count();
    const double meanLoss = window_.loss / window_.steps;
    appendBounded(r_.lossCurve, r_.step, meanLoss);
    csv_ << r_.step << ',' << r_.samples << ',' << std::fixed << std::setprecision(1) << elapsed() << ','
         << std::scientific << std::setprecision(4) << lr << ',' << meanLoss << ',' << std::fixed << std::setprecision(2)
         << rate << ',';
    if (valErr >= 0) csv_ << std::setprecision(3) << valErr;
    csv_ << '\n' << std::flush;
    if (!quiet_ && (validateNow || Clock::now() - lastLine_ > std::chrono::seconds(5))) {
      lastLine_ = Clock::now();
      std::cerr << progressLine(o_, r_, rate, meanLoss, lr, elapsed(), firstStep_) << std::endl;
    }
    window_ = LogWindow{};
  }

  // The end of a run: a last validation (unless interrupted, or just done), the checkpoint, the
  // summary line.
  TrainerResult finish(TrainerResult result) {
    if (root_ && !result.interrupted && (r_.validation.empty() || r_.validation.back().step != r_.step)) validate();
    checkpoint();
    result.steps = r_.step;
    result.samples = r_.samples;
    result.seconds = elapsed();
    result.validation = r_.validation;
    if (!quiet_)
      std::cerr << (result.interrupted ? "interrupted" : "finished") << " at step " << r_.step << " (" << r_.samples
                << " samples, " << hms(result.seconds) << "); checkpoint: " << checkpointPath_.string()
                << (result.interrupted ? " (resume with --resume " + checkpointPath_.string() + ")" : "") << "\n";
    return result;
  }

  cl::Context& ctx_;
  const TrainerOptions& o_;
  Communicator& comm_;
  const bool root_, quiet_;
  const std::filesystem::path checkpointPath_;
  nn::TrainingStep step_;
  std::optional<nn::WeightAverage> average_;  // rank 0's, when the run keeps one
  TrainingState r_;
  cl::Buffer trainingWeights_;  // the training weights, kept while the average is validated
  render::BatchPipeline pipeline_;
  std::optional<ValidationSet> validation_;  // rank 0's
  std::ofstream csv_;
  cl::Buffer input_, normals_;
  render::Batch batch_;
  const size_t params_;
  std::vector<float> sums_;  // the gradients, loss and failure flag summed over the ranks
  int64_t firstStep_ = 0;
  Clock::time_point start_, lastCheckpoint_, lastLine_;
  LogWindow window_;
};

}  // namespace

Trainer::Trainer(cl::Context& ctx, TrainerOptions options)
    : ctx_(ctx), o_(std::move(options)), comm_(o_.communicator ? o_.communicator : &alone_) {
  o_.model.validate();
  if (!o_.resumeFrom.empty()) {
    auto m = nn::ModelFile::load(o_.resumeFrom, &o_.model);
    if (!m.optimiserState)
      throw clps::Error("cannot resume from " + o_.resumeFrom.string() +
                        ": it holds no optimiser state (a model, not a checkpoint)");
    TrainingState st = TrainingState::parse(m.trainingState, o_.resumeFrom.string(), o_.resumeOverrides);
    resumeOptions(o_, m, st);
    resumed_ = std::make_shared<const Resumed>(Resumed{std::move(m), std::move(st)});
  }
  if (o_.batch < 1) throw clps::Error("training: the batch size must be >= 1");
  const int ranks = comm_->size();
  if (o_.batch % ranks != 0)
    throw clps::Error(o_.resumeFrom.empty()
                          ? "training: --batch " + std::to_string(o_.batch) + " is not divisible by the " +
                                std::to_string(ranks) + " ranks; choose a batch that is a multiple of mpirun's -np"
                          : "cannot resume from " + o_.resumeFrom.string() + " with " + std::to_string(ranks) +
                                " ranks: its batch " + std::to_string(o_.batch) +
                                " is not divisible by them; resume with a number of ranks that divides it");
  if (o_.maxSteps <= 0 && o_.maxSamples <= 0 && o_.maxSeconds <= 0)
    throw clps::Error("training: no stop condition (set a maximum number of steps, samples or a time limit)");
  if (o_.outDir.empty()) throw clps::Error("training: no output folder");
  if (!(o_.weightAverageDecay >= 0 && o_.weightAverageDecay < 1))
    throw clps::Error("training: the weight average's decay must be in [0, 1), got " + std::to_string(o_.weightAverageDecay));
  o_.data.seed = o_.seed;
  o_.data.batchSize = o_.batch;
  o_.data.sliceSize = o_.batch / ranks;
  o_.data.sliceBegin = comm_->rank() * o_.data.sliceSize;
  o_.data.maps.w = o_.model.w;
  o_.data.maps.b = o_.model.b;
  o_.data.threads = o_.dataThreads;
  if (resumed_) checkResumedData(o_, resumed_->file);
}

int64_t Trainer::startSamples() const { return resumed_ ? resumed_->state.samples : 0; }

TrainerResult Trainer::run(const std::atomic<bool>* stop) {
  TrainingRun run(ctx_, o_, resumed_.get(), *comm_);
  return run.until(stop);
}

}  // namespace clps::train
