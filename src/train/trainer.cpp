#include "clps/train/trainer.hpp"

#include <cctype>
#include <chrono>
#include <cstdio>
#include <fstream>
#include <functional>
#include <iomanip>
#include <iostream>
#include <sstream>

#include "clps/nn/model_file.hpp"
#include "clps/nn/training_step.hpp"
#include "clps/runtime/error.hpp"
#include "clps/train/validation.hpp"
#include "clps/util/atomic_file.hpp"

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

}  // namespace

nlohmann::json Trainer::dataRecipe(const render::PipelineConfig& d) {
  const auto& s = d.scenes;
  const auto& a = d.augmentation;
  const nlohmann::json augmentation = {{"max_light_angle_deg", {a.minAngle, a.maxAngle}},
                                       {"lights", {a.minLights, a.maxLights}},
                                       {"sparse_chance", a.sparseChance},
                                       {"dense_min_lights", a.denseMinLights},
                                       {"one_sided_chance", a.oneSidedChance},
                                       {"clustered_chance", a.clusteredChance},
                                       {"spread_chance", a.spreadChance},
                                       {"rotations", a.rotations},
                                       {"intensity_scale", {a.minScale, a.maxScale}}};
  if (d.captured)
    return {{"source", "objects on disk (clps-train --data), with the renderer's augmentation"},
            {"objects", d.captured->names()},
            {"seed", d.seed},
            {"w", d.maps.w},
            {"b", d.maps.b},
            {"augmentation", augmentation}};
  return {{"source", "clps renderer (src/render), rendered on the fly"},
          {"seed", d.seed},
          {"w", d.maps.w},
          {"b", d.maps.b},
          {"scenes_per_block", d.scenesPerBlock},
          {"samples_per_scene", d.samplesPerScene},
          {"scene_grid", s.gridSize},
          {"scene_lights", {s.minLights, s.maxLights}},
          {"light_jitter_deg", s.lightJitterDegrees},
          {"light_intensity_max_ratio", s.maxIntensityRatio},
          {"calibration_error", {{"direction_deg", s.calibrationDirectionDegrees}, {"intensity", s.calibrationIntensity}}},
          {"max_ambient", s.maxAmbient},
          {"noise", s.noise},
          {"exposure_level", {s.minExposureLevel, s.maxExposureLevel}},
          {"exposure_probe_pixels", s.exposureProbePixels},
          {"eight_bit_chance", s.eightBitChance},
          {"base_colour", {{"min", s.sampling.baseColour.min}, {"log_chance", s.sampling.baseColour.logChance}}},
          {"albedo_pattern_chance", s.sampling.patternChance},
          {"concave_chance", s.sampling.concaveChance},
          {"augmentation", augmentation}};
}

Trainer::Trainer(cl::Context& ctx, TrainerOptions options) : ctx_(ctx), o_(std::move(options)) {
  o_.model.validate();
  if (o_.batch < 1) throw clps::Error("training: the batch size must be >= 1");
  if (o_.maxSteps <= 0 && o_.maxSamples <= 0 && o_.maxSeconds <= 0)
    throw clps::Error("training: no stop condition (set a maximum number of steps, samples or a time limit)");
  if (o_.outDir.empty()) throw clps::Error("training: no output folder");
  o_.data.seed = o_.seed;
  o_.data.batchSize = o_.batch;
  o_.data.maps.w = o_.model.w;
  o_.data.maps.b = o_.model.b;
  o_.data.threads = o_.dataThreads;
}

TrainerResult Trainer::run(const std::atomic<bool>* stop) {
  namespace fs = std::filesystem;
  std::error_code ec;
  fs::create_directories(o_.outDir, ec);
  if (ec) throw clps::Error("cannot create the output folder " + o_.outDir.string() + ": " + ec.message());
  const fs::path checkpointPath = o_.outDir / "checkpoint.safetensors";
  const fs::path csvPath = o_.outDir / "log.csv";

  nn::TrainingStep step(ctx_, o_.model, o_.batch);
  TrainerResult result;
  int64_t steps = 0, samples = 0, nextBatch = 0;
  double elapsedBefore = 0;
  std::vector<std::pair<int64_t, double>> lossCurve;
  nlohmann::json initialisedFrom;  // --init: the weights this run started from (kept across resumes)

  if (!o_.resumeFrom.empty()) {
    const auto m = nn::ModelFile::load(o_.resumeFrom, &o_.model);
    if (!m.optimiserState)
      throw clps::Error("cannot resume from " + o_.resumeFrom.string() + ": it holds no optimiser state (a model, not a checkpoint)");
    const auto& st = m.trainingState;
    try {
      if (st.at("batch").get<int>() != o_.batch || st.at("seed").get<uint64_t>() != o_.seed)
        throw clps::Error("cannot resume from " + o_.resumeFrom.string() + ": it was trained with batch " +
                          std::to_string(st.at("batch").get<int>()) + " and seed " +
                          std::to_string(st.at("seed").get<uint64_t>()) +
                          "; resume with the same values so the data stream continues exactly");
      // The data source is part of the stream: resuming must keep it.
      const bool wasCaptured = m.dataRecipe.contains("objects");
      if (wasCaptured != static_cast<bool>(o_.data.captured) ||
          (wasCaptured && m.dataRecipe["objects"].get<std::vector<std::string>>() != o_.data.captured->names()))
        throw clps::Error("the training data differ from the checkpoint's (" + o_.resumeFrom.string() + ": " +
                          (wasCaptured ? "objects " + m.dataRecipe["objects"].dump() : std::string("rendered scenes")) +
                          "); resume with the same --data");
      // So is the recipe: the same stream position under another recipe is other data.
      const nlohmann::json recipe = dataRecipe(o_.data);
      if (m.dataRecipe != recipe)
        throw clps::Error("cannot resume from " + o_.resumeFrom.string() +
                          ": it was trained on another data recipe (the file's: " + m.dataRecipe.dump() +
                          "; this build's: " + recipe.dump() + "); start a new run from its weights with --init");
      if (st.contains("initialised_from")) initialisedFrom = st["initialised_from"];
      steps = st.at("step").get<int64_t>();
      samples = st.at("samples_seen").get<int64_t>();
      nextBatch = st.at("next_batch").get<int64_t>();
      elapsedBefore = st.at("elapsed_seconds").get<double>();
      for (const auto& v : st.at("validation"))
        result.validation.push_back({v.at(0).get<int64_t>(), v.at(1).get<int64_t>(), v.at(2).get<double>(), v.at(3).get<double>()});
      for (const auto& p : st.at("loss_curve")) lossCurve.emplace_back(p.at(0).get<int64_t>(), p.at(1).get<double>());
    } catch (const nlohmann::json::exception& e) {
      throw clps::Error("cannot resume from " + o_.resumeFrom.string() + ": bad training state: " + e.what());
    }
    step.net().setWeights(m.weights);
    step.optimiser().meanSquare().write(step.net().deviceFromDense(*m.optimiserState));
  } else if (!o_.initFrom.empty()) {
    // Fine-tuning: another run's weights, a fresh optimiser state and data stream.
    const auto m = nn::ModelFile::load(o_.initFrom, &o_.model);
    step.net().setWeights(m.weights);
    initialisedFrom = {{"file", o_.initFrom.filename().string()}, {"step", m.step}, {"samples_seen", m.samplesSeen}};
  } else {
    step.net().setWeights(nn::glorotUniformInit(o_.model, o_.seed));
  }

  render::BatchPipeline pipeline(o_.data, nextBatch);
  const ValidationSet validation(validationConfig(o_.seed, o_.data.maps, o_.dataThreads), o_.validationSamples);

  static const char* kCsvHeader = "step,samples,elapsed_s,lr,loss,samples_per_s,val_error_deg\n";
  if (!o_.resumeFrom.empty()) {
    // The log keeps the lines up to the checkpoint's step: after a crash it may run past it, and
    // the resumed run writes those steps again. (A log from another folder is not carried over.)
    std::ifstream old(csvPath);
    std::string kept = kCsvHeader, line;
    while (std::getline(old, line))
      if (!line.empty() && std::isdigit(static_cast<unsigned char>(line[0])) && std::stoll(line) <= steps)
        kept += line + "\n";
    writeFileAtomically(csvPath, kept);
  }
  std::ofstream csv(csvPath, o_.resumeFrom.empty() ? std::ios::trunc : std::ios::app);
  if (!csv) throw clps::Error("cannot write " + csvPath.string());
  if (o_.resumeFrom.empty()) csv << kCsvHeader;

  const auto start = Clock::now();
  auto elapsed = [&] { return elapsedBefore + std::chrono::duration<double>(Clock::now() - start).count(); };
  std::function<void(const fs::path&, bool)> saveCheckpoint;
  // best.safetensors: the weights of the lowest validation error so far (model selection on the
  // synthetic validation set; after a resume, "so far" includes the history before it).
  auto validate = [&] {
    const double err = validation.meanAngularError(ctx_, step.net());
    bool best = true;
    for (const auto& v : result.validation) best &= err < v.meanAngularError;
    result.validation.push_back({steps, samples, elapsed(), err});
    if (best && steps > 0) saveCheckpoint(o_.outDir / "best.safetensors", false);
    return err;
  };
  saveCheckpoint = [&](const fs::path& path, bool withState) {
    nn::ModelFile m;
    m.config = o_.model;
    m.weights = step.net().weights();
    if (withState) m.optimiserState = step.net().denseFromDevice(step.optimiser().meanSquare().readAll<float>());
    m.step = steps;
    m.samplesSeen = samples;
    m.dataRecipe = dataRecipe(o_.data);
    nlohmann::json val = nlohmann::json::array(), curve = nlohmann::json::array();
    for (const auto& v : result.validation) val.push_back({v.step, v.samples, v.seconds, v.meanAngularError});
    for (const auto& p : lossCurve) curve.push_back({p.first, p.second});
    m.trainingState = {{"step", steps},
                       {"samples_seen", samples},
                       {"next_batch", pipeline.nextBatchIndex()},
                       {"batch", o_.batch},
                       {"seed", o_.seed},
                       {"learning_rate", o_.schedule.at(samples)},
                       {"schedule", {{"base", o_.schedule.base}, {"decay", o_.schedule.decay}, {"every_samples", o_.schedule.everySamples}}},
                       {"elapsed_seconds", elapsed()},
                       {"validation", val},
                       {"loss_curve", curve}};
    if (!initialisedFrom.is_null()) m.trainingState["initialised_from"] = initialisedFrom;
    m.save(path);
  };
  // Every checkpoint also refreshes model.safetensors (the latest weights, what clps-infer reads)
  // and, on request, the curves.
  auto saveAll = [&] {
    saveCheckpoint(checkpointPath, true);
    saveCheckpoint(o_.outDir / "model.safetensors", false);
    if (o_.plot) plotCurves(o_.outDir / "curves.png", lossCurve, result.validation);
  };

  if (result.validation.empty()) {
    const double err = validate();
    if (!o_.quiet) std::cerr << "validation before training: " << std::fixed << std::setprecision(2) << err << " deg mean angular error on "
                             << validation.size() << " samples\n";
  }

  cl::Buffer input(ctx_, step.net().inputCount() * sizeof(float));
  cl::Buffer normals(ctx_, static_cast<size_t>(o_.batch) * 3 * sizeof(float));
  render::Batch batch;
  auto lastCheckpoint = Clock::now(), lastLine = Clock::now(), windowStart = Clock::now();
  int64_t windowSamples = 0;
  double windowLoss = 0;
  int windowSteps = 0;
  const int64_t firstStep = steps;

  auto done = [&] {
    return (o_.maxSteps > 0 && steps >= o_.maxSteps) || (o_.maxSamples > 0 && samples >= o_.maxSamples) ||
           (o_.maxSeconds > 0 && elapsed() >= o_.maxSeconds);
  };
  while (!done()) {
    if (stop && stop->load()) {
      result.interrupted = true;
      break;
    }
    pipeline.next(batch);
    input.write(batch.maps);
    normals.write(batch.normals);
    const double lr = o_.schedule.at(samples);
    step.run(input, normals, static_cast<float>(lr));
    const double loss = step.lastLoss();
    if (!std::isfinite(loss))
      throw clps::Error("training diverged: the loss is " + std::to_string(loss) + " at step " + std::to_string(steps + 1));
    ++steps;
    samples += o_.batch;
    result.losses.push_back(loss);
    result.lastLoss = loss;
    windowLoss += loss, ++windowSteps, windowSamples += o_.batch;

    const bool validateNow = o_.validateEverySteps > 0 && steps % o_.validateEverySteps == 0;
    double valErr = -1;
    if (validateNow) valErr = validate();
    if (steps % o_.logEverySteps == 0 || validateNow) {
      const double rate = windowSamples / std::chrono::duration<double>(Clock::now() - windowStart).count();
      const double meanLoss = windowLoss / windowSteps;
      appendBounded(lossCurve, steps, meanLoss);
      csv << steps << ',' << samples << ',' << std::fixed << std::setprecision(1) << elapsed() << ','
          << std::scientific << std::setprecision(4) << lr << ',' << meanLoss << ',' << std::fixed << std::setprecision(2)
          << rate << ',';
      if (valErr >= 0) csv << std::setprecision(3) << valErr;
      csv << '\n' << std::flush;
      if (!o_.quiet && (validateNow || Clock::now() - lastLine > std::chrono::seconds(5))) {
        lastLine = Clock::now();
        std::ostringstream line;
        line << "step " << steps << " | " << samples << " samples | " << std::fixed << std::setprecision(1) << rate
             << " samples/s | loss " << std::setprecision(5) << meanLoss << " | lr " << std::scientific
             << std::setprecision(2) << lr << std::fixed;
        if (!result.validation.empty())
          line << " | val " << std::setprecision(2) << result.validation.back().meanAngularError << " deg (step "
               << result.validation.back().step << ")";
        line << " | " << hms(elapsed()) << " elapsed";
        double left = -1;
        const double perStep = (elapsed() - elapsedBefore) / std::max<int64_t>(1, steps - firstStep);
        if (o_.maxSteps > 0) left = (o_.maxSteps - steps) * perStep;
        if (o_.maxSamples > 0) left = std::max(left, (o_.maxSamples - samples) / double(o_.batch) * perStep);
        if (o_.maxSeconds > 0) left = left < 0 ? o_.maxSeconds - elapsed() : std::min(left, o_.maxSeconds - elapsed());
        if (left >= 0) line << ", ~" << hms(left) << " left";
        std::cerr << line.str() << std::endl;
      }
      windowStart = Clock::now(), windowSamples = 0, windowLoss = 0, windowSteps = 0;
    }
    if (std::chrono::duration<double>(Clock::now() - lastCheckpoint).count() >= o_.checkpointEverySeconds) {
      saveAll();
      lastCheckpoint = Clock::now();
    }
  }

  if (!result.interrupted && (result.validation.empty() || result.validation.back().step != steps)) validate();
  saveAll();
  result.steps = steps;
  result.samples = samples;
  result.seconds = elapsed();
  if (!o_.quiet)
    std::cerr << (result.interrupted ? "interrupted" : "finished") << " at step " << steps << " (" << samples
              << " samples, " << hms(result.seconds) << "); checkpoint: " << checkpointPath.string()
              << (result.interrupted ? " (resume with --resume " + checkpointPath.string() + ")" : "") << "\n";
  return result;
}

}  // namespace clps::train
