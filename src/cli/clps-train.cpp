// clps-train: trains the network on data rendered on the fly (src/render), or cut from objects on
// disk with --data, on the chosen OpenCL device. Checkpoints every few minutes and on
// SIGINT/SIGTERM/SIGUSR1; --resume continues exactly. Under mpirun (a build with MPI), the
// processes train one model together: docs/training.md, "Several devices and nodes".
#include <csignal>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <functional>
#include <iostream>
#include <memory>
#include <optional>

#include "clps/cli/app.hpp"
#include "clps/cli/decoder_option.hpp"
#include "clps/nn/model_file.hpp"
#include "clps/render/captured.hpp"
#include "clps/train/recipe.hpp"
#include "clps/train/trainer.hpp"
#include "clps/train/validation.hpp"
#include "clps/util/paths.hpp"
#ifdef CLPS_HAVE_MPI
#include "clps/train/mpi_world.hpp"
#endif

namespace {
std::atomic<bool> gStop{false};
extern "C" void onSignal(int) {
  gStop.store(true);
}

// What a run writes into --out (docs/training.md, "Output folder"): the names that say a folder
// holds a run, and that --overwrite removes before the new run writes its own.
const char* const kRunFiles[] = {"checkpoint.safetensors", "model.safetensors", "best.safetensors", "log.csv", "curves.png",
                                 "snapshots"};

// The first of the run's files in `folder`, or "" when it holds none.
std::string runFileIn(const std::filesystem::path& folder) {
  for (const char* f : kRunFiles)
    if (clps::paths::exists(folder / f)) return f;
  return "";
}

// Whether `out` is the folder the checkpoint `checkpoint` is in (resuming in place).
bool isFolderOf(const std::filesystem::path& out, const std::filesystem::path& checkpoint) {
  std::error_code ec;
  const std::filesystem::path parent = checkpoint.parent_path().empty() ? "." : checkpoint.parent_path();
  return std::filesystem::equivalent(out, parent, ec) && !ec;
}
}  // namespace

int main(int argc, char** argv) {
  // Under mpirun this process is one rank of a data-parallel run (MPI_Init before the options:
  // it may take its own out of argv; the core share before the first OpenCL call).
  clps::train::Communicator* ranks = nullptr;  // the MPI world under mpirun
  int localRank = 0, localRanks = 1;            // this process's place on its node
#ifdef CLPS_HAVE_MPI
  std::unique_ptr<clps::train::MpiWorld> world;
  if (clps::train::MpiWorld::launched()) {
    world = std::make_unique<clps::train::MpiWorld>(&argc, &argv);
    world->shareCpuCores();
    ranks = world.get();
    localRank = world->localRank();
    localRanks = world->localSize();
  }
#else
  const char* worldSize = std::getenv("OMPI_COMM_WORLD_SIZE");
  if (worldSize && std::string(worldSize) != "1") {
    std::cerr << "clps-train: error: started by mpirun with " << worldSize
              << " processes, but this clps-train was built without MPI (install Open MPI, scripts/bootstrap.sh, "
                 "and rebuild); each process would train alone\n";
    return clps::cli::kExitBadInput;
  }
#endif
  CLI::App app{"clps-train: train the 4D U-Net heat-map model on rendered data (or objects on disk)", "clps-train"};
  clps::train::TrainerOptions o;
  std::string device, out, resume, evaluate;
  clps::nn::HeatmapDecoding decoding;
  std::vector<std::string> dataPaths;
  double hours = 0, checkpointMinutes = 5;
  app.add_option("-o,--out", out, "output folder (checkpoint, model, log.csv, curves.png); required unless --evaluate");
  app.add_option("--evaluate", evaluate,
                 "do not train: print this model's mean angular error on the validation set (--seed, "
                 "--validation-samples, --decoder) and exit")
      ->check(CLI::ExistingFile);
  clps::cli::addDecoderOption(app, decoding,
                              "heat-map decoding of --evaluate: com (the paper's, what the training log records) or log-parabola");
  std::string validationLightsText = "recipe";
  app.add_option("--validation-lights", validationLightsText,
                 "--evaluate: the validation samples' lights: recipe (the training recipe's light sets), all "
                 "(every light below 90 degrees: the paper's setting) or N (a random N of those)");
  app.add_option("--resume", resume,
                 "continue from this checkpoint (its configuration, batch, seed, schedule and validation settings are used)")
      ->check(CLI::ExistingFile);
  std::string init;
  app.add_option("--init", init,
                 "start a new run from this model's weights (fine-tuning; its configuration is used): fresh "
                 "optimiser state and data stream")
      ->check(CLI::ExistingFile)
      ->excludes("--resume");
  std::string recipeFile;
  app.add_option("--recipe", recipeFile,
                 "train on this data recipe: a JSON object of data_recipe's keys (docs/training.md) over the renderer's "
                 "defaults (--resume: the checkpoint's recipe)");
  std::vector<std::string> meshPaths, validationMeshPaths;
  double meshShare = 0.5;
  app.add_option("--meshes", meshPaths,
                 "also train on path-traced scenes of these meshes (files or folders; the recipe's \"meshes\")");
  app.add_option("--validation-meshes", validationMeshPaths,
                 "held-out meshes for the validation set's mesh scenes (never trained on; \"validation_meshes\")");
  auto* meshShareOpt = app.add_option("--mesh-share", meshShare, "share of the scenes that are mesh scenes (default 0.5)")
                           ->check(clps::cli::numberIn(0, 1));
  app.add_option("--data", dataPaths,
                 "train on these objects instead of rendered scenes: object folders (DiLiGenT or generic layout, "
                 "CyclesPS objects) or folders of them, with ground-truth normals (repeatable)");
  app.add_option("--steps", o.maxSteps, "stop after this many steps in total")->check(clps::cli::integerAtLeast(1));
  app.add_option("--samples", o.maxSamples, "stop after this many samples in total")->check(clps::cli::integerAtLeast(1));
  app.add_option("--hours", hours, "stop after this many hours of training in total")->check(clps::cli::positiveNumber());
  auto* batchOpt =
      app.add_option("--batch", o.batch, "batch size (the paper: 768 over 3 GPUs)")->check(clps::cli::integerIn(1, 1 << 20));
  auto* wOpt = app.add_option("--w", o.model.w, "observation-map size");
  auto* bOpt = app.add_option("--b", o.model.b, "spatial patch size (odd)");
  auto* fOpt = app.add_option("--f", o.model.f, "base channel count");
  auto* levelsOpt = app.add_option("--levels", o.model.levels, "U-Net poolings (B)");
  auto* convsOpt = app.add_option("--convs", o.model.convsPerLevel, "3x3 convolutions per U-Net level");
  // The schedule's options; on --resume, each one not given keeps the checkpoint's value.
  auto* lrOpt = app.add_option("--lr", o.schedule.base, "initial learning rate (--resume: the checkpoint's unless given)")
                    ->check(clps::cli::positiveNumber());
  auto* lrDecayOpt = app.add_option("--lr-decay", o.schedule.decay, "learning-rate factor per --lr-every samples, in (0, 1]")
                         ->check(clps::cli::numberIn(0, 1, true));
  auto* lrEveryOpt = app.add_option("--lr-every", o.schedule.everySamples, "samples between learning-rate decays")
                         ->check(clps::cli::integerAtLeast(1));
  auto* lrFromOpt = app.add_option("--lr-decay-from", o.schedule.decayFromSamples,
                                   "samples seen before the first decay (the rate is --lr until then; e.g. a final anneal)")
                        ->check(clps::cli::integerAtLeast(0));
  auto* seedOpt = app.add_option("--seed", o.seed, "seed of the data stream and the initial weights (0 to 2^63 - 1)")
                      ->check(clps::cli::integerAtLeast(0));
  app.add_option("--data-threads", o.dataThreads, "renderer threads")->check(clps::cli::integerIn(1, 1024));
  auto* validationSamplesOpt =
      app.add_option("--validation-samples", o.validationSamples, "size of the held-out validation set (--resume: the checkpoint's)")
          ->check(clps::cli::integerIn(1, 1 << 24));
  auto* validateEveryOpt =
      app.add_option("--validate-every", o.validateEverySteps,
                     "steps between validations (0: only at the end; --resume: the checkpoint's unless given)")
          ->check(clps::cli::integerAtLeast(0));
  auto* snapshotEveryOpt =
      app.add_option("--snapshot-every", o.snapshotEverySteps,
                     "steps between snapshots of the weights, OUT/snapshots/step-<steps>.safetensors (0: none; --resume: "
                     "the checkpoint's unless given)")
          ->check(clps::cli::integerAtLeast(0));
  auto* averageOpt = app.add_option("--weight-average", o.weightAverageDecay,
                                    "keep a moving average of the weights with this decay per step, in [0, 1) (0: none; "
                                    "e.g. 0.999: about the last 1,000 steps), validate it and write it as the model "
                                    "(--resume: the checkpoint's)")
                         ->check(clps::cli::numberIn(0, 0.999999));
  app.add_option("--checkpoint-minutes", checkpointMinutes, "minutes between checkpoints")->check(clps::cli::positiveNumber());
  auto* logEveryOpt = app.add_option("--log-every", o.logEverySteps, "steps between log lines (--resume: the checkpoint's unless given)")
                         ->check(clps::cli::integerAtLeast(1));
  bool overwrite = false;
  app.add_flag("--overwrite", overwrite,
               "start afresh (or resume another run's checkpoint) in an --out folder that holds a run: its files are "
               "removed first");
  app.add_flag("--plot", o.plot, "write curves.png (--resume: also when the checkpoint's run did)");
  clps::cli::addDeviceOption(app, device);
  clps::cli::addConvOption(app);
  for (CLI::Option* opt : app.get_options()) opt->capture_default_str();  // --help shows the defaults

  // Under mpirun a rank whose options do not parse ends every rank: the others would wait for it
  // for ever in their first collective.
  std::function<void(const std::string&)> onUsageError;
#ifdef CLPS_HAVE_MPI
  if (world && world->size() > 1) onUsageError = [&](const std::string& message) { world->abortAll(message, clps::cli::kExitBadInput); };
#endif
  return clps::cli::run(app, argc, argv, [&] {
    if (!evaluate.empty()) {
      // 0: the recipe's light sets, -1: all lights, N > 0: a random N of them.
      int validationLights = 0;
      if (validationLightsText == "all") {
        validationLights = -1;
      } else if (validationLightsText != "recipe") {
        try {
          size_t used = 0;
          validationLights = std::stoi(validationLightsText, &used);
          if (used != validationLightsText.size() || validationLights < 1) throw std::invalid_argument("");
        } catch (const std::logic_error&) {
          throw clps::Error("--validation-lights: recipe, all or a positive number of lights, got '" +
                                      validationLightsText + "'");
        }
      }
      // --validation-meshes: the set holds their mesh scenes at --mesh-share (1: only them).
      clps::render::PipelineConfig meshes;
      if (!validationMeshPaths.empty())
        clps::train::applyRecipe({{"validation_meshes", validationMeshPaths}, {"mesh_share", meshShare}}, meshes,
                                 "--validation-meshes", false);
      auto choice = clps::cl::selectDevice(device);
      clps::cl::Context ctx(choice.device);
      const double err =
          clps::train::validationErrorOfModel(ctx, evaluate, o.seed, o.validationSamples, o.dataThreads, decoding,
                                              validationLights, meshes);
      std::cout << "validation mean angular error: " << err << " deg (" << evaluate << ", " << o.validationSamples
                << " samples of seed " << o.seed << ", decoder " << clps::nn::decodingName(decoding)
                << ", lights: " << (validationLights > 0 ? std::to_string(validationLights) + " each" : validationLightsText)
                << (validationMeshPaths.empty() ? std::string() : ", mesh scenes at share " + std::to_string(meshShare))
                << ")\n";
      return 0;
    }
    // Every rank checks its options and opens its device before any rank writes to --out; a
    // failure on any of them stops them all here, together (not one waiting for another).
    clps::train::SingleProcess alone;
    clps::train::Communicator& comm = ranks ? *ranks : alone;
    std::unique_ptr<clps::cl::Context> ctx;
    std::unique_ptr<clps::train::Trainer> trainer;
    std::exception_ptr setupError;
    int64_t resumedSamples = 0;  // where the schedule stands at the start
    bool clearOut = false;       // --overwrite: remove the earlier run's files before training
    try {
      if (out.empty()) throw clps::Error("--out is required (unless --evaluate)");
      // A folder that holds a run is not silently replaced: continue it, or say so. A checkpoint
      // resumed into another run's folder would replace that run's files and mix the two logs.
      const bool inPlace = !resume.empty() && isFolderOf(out, resume);
      if (!inPlace && !overwrite)
        if (const std::string f = runFileIn(out); !f.empty())
          throw clps::Error(out + " already holds a training run (" + f + ")" +
                            (resume.empty() ? ": continue it with --resume " +
                                                  (std::filesystem::path(out) / "checkpoint.safetensors").string() +
                                                  ", start afresh with --overwrite, or choose another --out"
                                            : ", not the run of " + resume +
                                                  ": resume into an empty or new folder, or give --overwrite to replace it"));
      clearOut = overwrite && !inPlace;
      o.outDir = out;
      o.maxSeconds = hours * 3600;
      o.checkpointEverySeconds = checkpointMinutes * 60;
      // The checkpoint (--resume) or the initial model (--init), read once: it decides the
      // configuration; a checkpoint also the recipe and what must stay the same for the run to
      // continue exactly.
      const std::string& from = resume.empty() ? init : resume;
      std::optional<clps::nn::ModelFile> fromFile;
      if (!from.empty()) fromFile = clps::nn::ModelFile::load(from);
      // The data recipe: a resume's is its checkpoint's, so that the stream continues on the same
      // data; a new run's is --recipe's fields over the renderer's defaults.
      const bool objectsOnDisk = !dataPaths.empty();
      if (!resume.empty()) {
        if (!recipeFile.empty())
          throw clps::Error("--recipe: a resume continues on its checkpoint's recipe (" + resume +
                            "); to train its weights on another, start a new run with --init " + resume + " --recipe " +
                            recipeFile);
        try {
          clps::train::applyRecipe(clps::train::recipeOfModelFile(fromFile->dataRecipe), o.data, resume, objectsOnDisk);
        } catch (const clps::Error& e) {
          throw clps::Error("cannot resume from " + resume + ": its data recipe is not one this build renders (" + e.what() +
                            "); start a new run from its weights with --init");
        }
      } else if (!recipeFile.empty()) {
        nlohmann::json recipe;
        try {
          recipe = nlohmann::json::parse(clps::paths::readRegularFile(recipeFile, 1 << 20));
        } catch (const nlohmann::json::exception& e) {
          throw clps::Error(recipeFile + ": not JSON (" + e.what() + ")");
        }
        clps::train::applyRecipe(recipe, o.data, recipeFile, objectsOnDisk);
      }
      // --meshes, --validation-meshes and --mesh-share: the recipe's keys of the same names.
      nlohmann::json meshRecipe = nlohmann::json::object();
      if (!meshPaths.empty()) meshRecipe["meshes"] = meshPaths;
      if (!validationMeshPaths.empty()) meshRecipe["validation_meshes"] = validationMeshPaths;
      if (meshShareOpt->count()) meshRecipe["mesh_share"] = meshShare;
      if (!meshRecipe.empty()) {
        if (!resume.empty())
          throw clps::Error("--meshes, --validation-meshes, --mesh-share: a resume continues on its checkpoint's recipe (" +
                            resume + ")");
        clps::train::applyRecipe(meshRecipe, o.data, "--meshes", objectsOnDisk);
      }
      if (objectsOnDisk) {
        std::vector<std::filesystem::path> paths(dataPaths.begin(), dataPaths.end());
        o.data.captured = std::make_shared<clps::render::CapturedObjects>(clps::render::CapturedObjects::load(paths),
                                                                          o.data.augmentation);
        if (comm.root())
          std::cerr << "training data: " << o.data.captured->objects() << " objects on disk, "
                    << o.data.captured->candidatePixels() << " pixels with ground truth\n";
      }
      if (fromFile) {
        const clps::nn::ModelFile& m = *fromFile;
        auto keep = [&](CLI::Option* opt, int fileValue, int& value, const char* name) {
          if (opt->count() && value != fileValue)
            throw clps::Error("--" + std::string(name) + " " + std::to_string(value) + " differs from the checkpoint's " +
                              std::to_string(fileValue) + " (" + from + ")");
          value = fileValue;
        };
        keep(wOpt, m.config.w, o.model.w, "w");
        keep(bOpt, m.config.b, o.model.b, "b");
        keep(fOpt, m.config.f, o.model.f, "f");
        keep(levelsOpt, m.config.levels, o.model.levels, "levels");
        keep(convsOpt, m.config.convsPerLevel, o.model.convsPerLevel, "convs");
        if (!resume.empty()) {
          resumedSamples = static_cast<int64_t>(m.samplesSeen);
          // A checkpoint's field of the wrong type or range is the file's fault: named, exit 2.
          // `name` is the field's path below training_state, `in` the object holding it.
          auto field = [&](const nlohmann::json& in, const std::string& name, uint64_t lo, uint64_t max) {
            const std::string key = name.substr(name.rfind('.') + 1);
            const auto& v = in.contains(key) ? in[key] : nlohmann::json();
            if (!v.is_number_unsigned() || v.get<uint64_t>() < lo || v.get<uint64_t>() > max)
              throw clps::Error(resume + ": training_state." + name + " is not an integer from " + std::to_string(lo) +
                                " to " + std::to_string(max) + " (" + v.dump() + ")");
            return v.get<uint64_t>();
          };
          // A positive number, at most 1 (a rate's decay) or below 1 (the weight average's: 1
          // would never move).
          enum class Bound { None, UpToOne, BelowOne };
          auto number = [&](const nlohmann::json& in, const std::string& name, Bound bound) {
            const std::string key = name.substr(name.rfind('.') + 1);
            const auto& v = in.contains(key) ? in[key] : nlohmann::json();
            const double x = v.is_number() ? v.get<double>() : 0;
            if (!(x > 0) || !std::isfinite(x) || (bound == Bound::UpToOne && x > 1) || (bound == Bound::BelowOne && x >= 1))
              throw clps::Error(resume + ": training_state." + name + " is not " +
                                (bound == Bound::UpToOne    ? "a number in (0, 1]"
                                 : bound == Bound::BelowOne ? "a number in (0, 1)"
                                                            : "a positive number") +
                                " (" + v.dump() + ")");
            return x;
          };
          const auto& st = m.trainingState;
          if (st.contains("batch")) keep(batchOpt, static_cast<int>(field(st, "batch", 0, 1 << 20)), o.batch, "batch");
          if (st.contains("schedule")) {
            const auto& sch = st["schedule"];
            constexpr uint64_t kMaxSamples = INT64_MAX;
            if (!lrOpt->count()) o.schedule.base = number(sch, "schedule.base", Bound::None);
            if (!lrDecayOpt->count()) o.schedule.decay = number(sch, "schedule.decay", Bound::UpToOne);
            if (!lrEveryOpt->count())
              o.schedule.everySamples = static_cast<int64_t>(field(sch, "schedule.every_samples", 1, kMaxSamples));
            if (!lrFromOpt->count() && sch.contains("decay_from_samples"))
              o.schedule.decayFromSamples = static_cast<int64_t>(field(sch, "schedule.decay_from_samples", 0, kMaxSamples));
          }
          // The settings that decide what the run computes besides the step itself: a resume
          // validates on the same set, at the same steps, and logs and snapshots as before.
          if (st.contains("validation_samples"))
            keep(validationSamplesOpt, static_cast<int>(field(st, "validation_samples", 1, 1 << 24)), o.validationSamples,
                 "validation-samples");
          if (!validateEveryOpt->count() && st.contains("validate_every_steps"))
            o.validateEverySteps = static_cast<int64_t>(field(st, "validate_every_steps", 0, INT64_MAX));
          if (!snapshotEveryOpt->count() && st.contains("snapshot_every_steps"))
            o.snapshotEverySteps = static_cast<int64_t>(field(st, "snapshot_every_steps", 0, INT64_MAX));
          if (!logEveryOpt->count() && st.contains("log_every_steps"))
            o.logEverySteps = static_cast<int64_t>(field(st, "log_every_steps", 1, INT64_MAX));
          if (st.contains("plot") && st["plot"].is_boolean()) o.plot = o.plot || st["plot"].get<bool>();
          if (!averageOpt->count())
            o.weightAverageDecay =
                st.contains("weight_average") ? number(st["weight_average"], "weight_average.decay", Bound::BelowOne) : 0;
          if (m.trainingState.contains("seed")) {
            const auto s = field(st, "seed", 0, UINT64_MAX);
            if (seedOpt->count() && s != o.seed) throw clps::Error("--seed differs from the checkpoint's (" + resume + ")");
            o.seed = s;
          }
        }
        o.resumeFrom = resume;
        o.initFrom = init;
      }
      const auto choice = comm.size() > 1 ? clps::cl::selectDeviceForRank(device, localRank, localRanks)
                                          : clps::cl::selectDevice(device);
      // One write per line: the ranks share the terminal.
      std::cerr << (comm.size() > 1 ? "rank " + std::to_string(comm.rank()) + " of " + std::to_string(comm.size()) + ": " : "") +
                       "device: [" + std::to_string(choice.device.index) + "] " + choice.device.label() + " (" + choice.reason +
                       "), " + std::to_string(choice.device.computeUnits) + " compute units\n";
      if (comm.root())
        std::cerr << "model: " << o.model.describe() << ", " << o.model.parameterCount() << " parameters; batch " << o.batch
                  << (comm.size() > 1 ? " (" + std::to_string(o.batch / std::max(1, comm.size())) + " per rank)" : "")
                  << "; output " << out << "\n"
                  << "learning rate: " << o.schedule.base << " x " << o.schedule.decay << " per " << o.schedule.everySamples
                  << " samples" << (o.schedule.decayFromSamples ? " after " + std::to_string(o.schedule.decayFromSamples) : "")
                  << "; now " << o.schedule.at(resumedSamples) << "\n";
      ctx = std::make_unique<clps::cl::Context>(choice.device);
      o.communicator = &comm;
      trainer = std::make_unique<clps::train::Trainer>(*ctx, o);
    } catch (...) {
      setupError = std::current_exception();
    }
    if (comm.orAll(setupError ? 1u : 0u)) {
      if (setupError) std::rethrow_exception(setupError);
      throw clps::train::StoppedTogether("rank " + std::to_string(comm.rank()) +
                                         ": stopped: another rank could not start (its message says why)");
    }
    std::signal(SIGINT, onSignal);
    std::signal(SIGTERM, onSignal);
    std::signal(SIGUSR1, onSignal);  // what mpirun forwards to every rank (it ends them on SIGINT/SIGTERM)
    clps::train::TrainerResult r;
    try {
      // --overwrite: the earlier run's files go once every rank has started, so that a run that
      // cannot start leaves them; none of them (curves.png, snapshots/) stays beside the new run's.
      if (clearOut && comm.root())
        for (const char* f : kRunFiles) {
          std::error_code ec;
          std::filesystem::remove_all(std::filesystem::path(out) / f, ec);
          if (ec) throw clps::Error("cannot remove " + (std::filesystem::path(out) / f).string() + ": " + ec.message());
        }
      r = trainer->run(&gStop);
    } catch (const clps::train::StoppedTogether&) {
      throw;
    } catch (const std::exception& e) {
      // One rank's failure outside a step (e.g. rank 0 writing a file): the others cannot learn
      // of it in a collective, so every rank is ended.
#ifdef CLPS_HAVE_MPI
      if (world && world->size() > 1) world->abortAll(e.what(), clps::cli::kExitBadInput);
#endif
      throw;
    }
    if (!r.validation.empty() && comm.root())
      std::cout << "validation mean angular error: " << r.validation.front().meanAngularError << " deg at step "
                << r.validation.front().step << " -> " << r.validation.back().meanAngularError << " deg at step "
                << r.validation.back().step << "\n";
    return 0;
  }, onUsageError);
}
