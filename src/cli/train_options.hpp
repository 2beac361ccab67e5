// clps-train's options (docs/training.md) and what they become: the TrainerOptions of a run,
// with the output folder checked and the --resume / --init file's configuration and recipe, or
// an --evaluate of a model file. src/cli/clps-train.cpp runs it, as one rank under mpirun.
#pragma once

#include <CLI/CLI.hpp>

#include <cstdint>
#include <filesystem>
#include <iostream>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "clps/cli/app.hpp"
#include "clps/cli/decoder_option.hpp"
#include "clps/nn/model_file.hpp"
#include "clps/render/captured.hpp"
#include "clps/runtime/error.hpp"
#include "clps/train/recipe.hpp"
#include "clps/train/trainer.hpp"
#include "clps/train/validation.hpp"
#include "clps/util/paths.hpp"

namespace clps::cli {

struct TrainTool {
  // What a run writes into --out (docs/training.md, "Output folder"): the names that say a folder
  // holds a run, and that --overwrite removes before the new run writes its own.
  static constexpr const char* kRunFiles[] = {"checkpoint.safetensors", "model.safetensors", "best.safetensors",
                                              "log.csv", "curves.png", "snapshots"};

  train::TrainerOptions o;
  std::string device, out, resume, init, evaluate, recipeFile, validationLightsText = "recipe";
  nn::HeatmapDecoding decoding{};
  std::vector<std::string> dataPaths, meshPaths, validationMeshPaths;
  double meshShare = 0.5, hours = 0, checkpointMinutes = 5;
  bool overwrite = false;
  // The options whose being given matters: the configuration a model file fixes, the settings
  // a resume takes from its checkpoint unless given.
  CLI::Option *meshShareOpt = nullptr, *batchOpt = nullptr, *wOpt = nullptr, *bOpt = nullptr, *fOpt = nullptr,
              *levelsOpt = nullptr, *convsOpt = nullptr, *lrOpt = nullptr, *lrDecayOpt = nullptr, *lrEveryOpt = nullptr,
              *lrFromOpt = nullptr, *seedOpt = nullptr, *validationSamplesOpt = nullptr, *validateEveryOpt = nullptr,
              *snapshotEveryOpt = nullptr, *averageOpt = nullptr, *logEveryOpt = nullptr;

  void add(CLI::App& app) {
    app.add_option("-o,--out", out, "output folder (checkpoint, model, log.csv, curves.png); required unless --evaluate");
    app.add_option("--evaluate", evaluate,
                   "do not train: print this model's mean angular error on the validation set (--seed, "
                   "--validation-samples, --decoder) and exit")
        ->check(CLI::ExistingFile);
    addDecoderOption(app, decoding,
                                "heat-map decoding of --evaluate: com (the paper's, what the training log records) or log-parabola");
    app.add_option("--validation-lights", validationLightsText,
                   "--evaluate: the validation samples' lights: recipe (the training recipe's light sets), all "
                   "(every light below 90 degrees: the paper's setting) or N (a random N of those)");
    app.add_option("--resume", resume,
                   "continue from this checkpoint (its configuration, batch, seed, schedule and validation settings are used)")
        ->check(CLI::ExistingFile);
    app.add_option("--init", init,
                   "start a new run from this model's weights (fine-tuning; its configuration is used): fresh "
                   "optimiser state and data stream")
        ->check(CLI::ExistingFile)
        ->excludes("--resume");
    app.add_option("--recipe", recipeFile,
                   "train on this data recipe: a JSON object of data_recipe's keys (docs/training.md) over the renderer's "
                   "defaults (--resume: the checkpoint's recipe)");
    app.add_option("--meshes", meshPaths,
                   "also train on path-traced scenes of these meshes (files or folders; the recipe's \"meshes\")");
    app.add_option("--validation-meshes", validationMeshPaths,
                   "held-out meshes for the validation set's mesh scenes (never trained on; \"validation_meshes\")");
    meshShareOpt = app.add_option("--mesh-share", meshShare, "share of the scenes that are mesh scenes (default 0.5)")
                             ->check(numberIn(0, 1));
    app.add_option("--data", dataPaths,
                   "train on these objects instead of rendered scenes: object folders (DiLiGenT or generic layout, "
                   "CyclesPS objects) or folders of them, with ground-truth normals (repeatable)");
    app.add_option("--steps", o.maxSteps, "stop after this many steps in total")->check(integerAtLeast(1));
    app.add_option("--samples", o.maxSamples, "stop after this many samples in total")->check(integerAtLeast(1));
    app.add_option("--hours", hours, "stop after this many hours of training in total")->check(positiveNumber());
    batchOpt =
        app.add_option("--batch", o.batch, "batch size (the paper: 768 over 3 GPUs)")->check(integerIn(1, 1 << 20));
    wOpt = app.add_option("--w", o.model.w, "observation-map size");
    bOpt = app.add_option("--b", o.model.b, "spatial patch size (odd)");
    fOpt = app.add_option("--f", o.model.f, "base channel count");
    levelsOpt = app.add_option("--levels", o.model.levels, "U-Net poolings (B)");
    convsOpt = app.add_option("--convs", o.model.convsPerLevel, "3x3 convolutions per U-Net level");
    // The schedule's options; on --resume, each one not given keeps the checkpoint's value.
    lrOpt = app.add_option("--lr", o.schedule.base, "initial learning rate (--resume: the checkpoint's unless given)")
                      ->check(positiveNumber());
    lrDecayOpt = app.add_option("--lr-decay", o.schedule.decay, "learning-rate factor per --lr-every samples, in (0, 1]")
                           ->check(numberIn(0, 1, true));
    lrEveryOpt = app.add_option("--lr-every", o.schedule.everySamples, "samples between learning-rate decays")
                           ->check(integerAtLeast(1));
    lrFromOpt = app.add_option("--lr-decay-from", o.schedule.decayFromSamples,
                                     "samples seen before the first decay (the rate is --lr until then; e.g. a final anneal)")
                          ->check(integerAtLeast(0));
    seedOpt = app.add_option("--seed", o.seed, "seed of the data stream and the initial weights (0 to 2^63 - 1)")
                        ->check(integerAtLeast(0));
    app.add_option("--data-threads", o.dataThreads, "renderer threads")->check(integerIn(1, 1024));
    validationSamplesOpt =
        app.add_option("--validation-samples", o.validationSamples, "size of the held-out validation set (--resume: the checkpoint's)")
            ->check(integerIn(1, 1 << 24));
    validateEveryOpt =
        app.add_option("--validate-every", o.validateEverySteps,
                       "steps between validations (0: only at the end; --resume: the checkpoint's unless given)")
            ->check(integerAtLeast(0));
    snapshotEveryOpt =
        app.add_option("--snapshot-every", o.snapshotEverySteps,
                       "steps between snapshots of the weights, OUT/snapshots/step-<steps>.safetensors (0: none; --resume: "
                       "the checkpoint's unless given)")
            ->check(integerAtLeast(0));
    averageOpt = app.add_option("--weight-average", o.weightAverageDecay,
                                      "keep a moving average of the weights with this decay per step, in [0, 1) (0: none; "
                                      "e.g. 0.999: about the last 1,000 steps), validate it and write it as the model "
                                      "(--resume: the checkpoint's)")
                           ->check(numberIn(0, 0.999999));
    app.add_option("--checkpoint-minutes", checkpointMinutes, "minutes between checkpoints")->check(positiveNumber());
    logEveryOpt = app.add_option("--log-every", o.logEverySteps, "steps between log lines (--resume: the checkpoint's unless given)")
                           ->check(integerAtLeast(1));
    app.add_flag("--overwrite", overwrite,
                 "start afresh (or resume another run's checkpoint) in an --out folder that holds a run: its files are "
                 "removed first");
    app.add_flag("--plot", o.plot, "write curves.png (--resume: also when the checkpoint's run did)");
    addDeviceOption(app, device);
    addConvOption(app);
    for (CLI::Option* opt : app.get_options()) opt->capture_default_str();  // --help shows the defaults
  }

  // --evaluate: the model's validation error, printed.
  int evaluateModel() const {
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
      throw Error("--validation-lights: recipe, all or a positive number of lights, got '" +
                                  validationLightsText + "'");
    }
  }
  // --validation-meshes: the set holds their mesh scenes at --mesh-share (1: only them).
  render::PipelineConfig meshes;
  if (!validationMeshPaths.empty())
    train::applyRecipe({{"validation_meshes", validationMeshPaths}, {"mesh_share", meshShare}}, meshes,
                             "--validation-meshes", false);
  auto choice = cl::selectDevice(device);
  cl::Context ctx(choice.device);
  const double err =
      train::validationErrorOfModel(ctx, evaluate, o.seed, o.validationSamples, o.dataThreads, decoding,
                                          validationLights, meshes);
  std::cout << "validation mean angular error: " << err << " deg (" << evaluate << ", " << o.validationSamples
            << " samples of seed " << o.seed << ", decoder " << nn::decodingName(decoding)
            << ", lights: " << (validationLights > 0 ? std::to_string(validationLights) + " each" : validationLightsText)
            << (validationMeshPaths.empty() ? std::string() : ", mesh scenes at share " + std::to_string(meshShare))
            << ")\n";
  return 0;
  }

  // Checks the options and --out, reads the model file a run starts from and fills `o` (but its
  // communicator); returns whether --out holds an earlier run to remove before training
  // (--overwrite). `root`: this process writes the output (rank 0) and reports.
  bool prepare(bool root) {
    if (out.empty()) throw Error("--out is required (unless --evaluate)");
    // A folder that holds a run is not silently replaced: continue it, or say so. A checkpoint
    // resumed into another run's folder would replace that run's files and mix the two logs.
    const bool inPlace = !resume.empty() && isFolderOf(out, resume);
    if (!inPlace && !overwrite)
      if (const std::string f = runFileIn(out); !f.empty())
        throw Error(out + " already holds a training run (" + f + ")" +
                          (resume.empty() ? ": continue it with --resume " +
                                                (std::filesystem::path(out) / "checkpoint.safetensors").string() +
                                                ", start afresh with --overwrite, or choose another --out"
                                          : ", not the run of " + resume +
                                                ": resume into an empty or new folder, or give --overwrite to replace it"));
    o.outDir = out;
    o.maxSeconds = hours * 3600;
    o.checkpointEverySeconds = checkpointMinutes * 60;
    // The checkpoint (--resume) or the initial model (--init), read once: it decides the
    // configuration; a checkpoint also the recipe and what must stay the same for the run to
    // continue exactly.
    const std::string& from = resume.empty() ? init : resume;
    std::optional<nn::ModelFile> fromFile;
    if (!from.empty()) fromFile = nn::ModelFile::load(from);
    // The data recipe: a resume's is its checkpoint's, so that the stream continues on the same
    // data; a new run's is --recipe's fields over the renderer's defaults.
    const bool objectsOnDisk = !dataPaths.empty();
    if (!resume.empty()) {
      if (!recipeFile.empty())
        throw Error("--recipe: a resume continues on its checkpoint's recipe (" + resume +
                          "); to train its weights on another, start a new run with --init " + resume + " --recipe " +
                          recipeFile);
      try {
        train::applyRecipe(train::recipeOfModelFile(fromFile->dataRecipe), o.data, resume, objectsOnDisk);
      } catch (const Error& e) {
        throw Error("cannot resume from " + resume + ": its data recipe is not one this build renders (" + e.what() +
                          "); start a new run from its weights with --init");
      }
    } else if (!recipeFile.empty()) {
      nlohmann::json recipe;
      try {
        recipe = nlohmann::json::parse(paths::readRegularFile(recipeFile, 1 << 20));
      } catch (const nlohmann::json::exception& e) {
        throw Error(recipeFile + ": not JSON (" + e.what() + ")");
      }
      train::applyRecipe(recipe, o.data, recipeFile, objectsOnDisk);
    }
    // --meshes, --validation-meshes and --mesh-share: the recipe's keys of the same names.
    nlohmann::json meshRecipe = nlohmann::json::object();
    if (!meshPaths.empty()) meshRecipe["meshes"] = meshPaths;
    if (!validationMeshPaths.empty()) meshRecipe["validation_meshes"] = validationMeshPaths;
    if (meshShareOpt->count()) meshRecipe["mesh_share"] = meshShare;
    if (!meshRecipe.empty()) {
      if (!resume.empty())
        throw Error("--meshes, --validation-meshes, --mesh-share: a resume continues on its checkpoint's recipe (" +
                          resume + ")");
      train::applyRecipe(meshRecipe, o.data, "--meshes", objectsOnDisk);
    }
    if (objectsOnDisk) {
      std::vector<std::filesystem::path> paths(dataPaths.begin(), dataPaths.end());
      o.data.captured = std::make_shared<render::CapturedObjects>(render::CapturedObjects::load(paths),
                                                                        o.data.augmentation);
      if (root)
        std::cerr << "training data: " << o.data.captured->objects() << " objects on disk, "
                  << o.data.captured->candidatePixels() << " pixels with ground truth\n";
    }
    if (fromFile) {
      const nn::ModelFile& m = *fromFile;
      auto keep = [&](CLI::Option* opt, int fileValue, int& value, const char* name) {
        if (opt->count() && value != fileValue)
          throw Error("--" + std::string(name) + " " + std::to_string(value) + " differs from the checkpoint's " +
                            std::to_string(fileValue) + " (" + from + ")");
        value = fileValue;
      };
      keep(wOpt, m.config.w, o.model.w, "w");
      keep(bOpt, m.config.b, o.model.b, "b");
      keep(fOpt, m.config.f, o.model.f, "f");
      keep(levelsOpt, m.config.levels, o.model.levels, "levels");
      keep(convsOpt, m.config.convsPerLevel, o.model.convsPerLevel, "convs");
      // A resume takes the rest of its settings from the checkpoint (train::TrainingState),
      // each option given in place of its part.
      auto& given = o.resumeOverrides;
      given.lrBase = lrOpt->count(), given.lrDecay = lrDecayOpt->count(), given.lrEvery = lrEveryOpt->count();
      given.lrDecayFrom = lrFromOpt->count(), given.validateEvery = validateEveryOpt->count();
      given.snapshotEvery = snapshotEveryOpt->count(), given.logEvery = logEveryOpt->count();
      given.weightAverage = averageOpt->count(), given.validationSamples = validationSamplesOpt->count();
      given.batch = batchOpt->count(), given.seed = seedOpt->count();
      o.resumeFrom = resume;
      o.initFrom = init;
    }
    return overwrite && !inPlace;
  }

  // --overwrite: the earlier run's files, none of which (curves.png, snapshots/) may stay beside
  // the new run's.
  void removeEarlierRun() const {
    for (const char* f : kRunFiles) {
      std::error_code ec;
      std::filesystem::remove_all(std::filesystem::path(out) / f, ec);
      if (ec) throw Error("cannot remove " + (std::filesystem::path(out) / f).string() + ": " + ec.message());
    }
  }

 private:
  // The first of the run's files in `folder`, or "" when it holds none.
  static std::string runFileIn(const std::filesystem::path& folder) {
    for (const char* f : kRunFiles)
      if (paths::exists(folder / f)) return f;
    return "";
  }
  // Whether `out` is the folder the checkpoint `checkpoint` is in (resuming in place).
  static bool isFolderOf(const std::filesystem::path& out, const std::filesystem::path& checkpoint) {
    std::error_code ec;
    const std::filesystem::path parent = checkpoint.parent_path().empty() ? "." : checkpoint.parent_path();
    return std::filesystem::equivalent(out, parent, ec) && !ec;
  }
};

}  // namespace clps::cli
