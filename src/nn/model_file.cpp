#include "clps/nn/model_file.hpp"

#include <algorithm>
#include <cmath>

#include "clps/nn/safetensors.hpp"
#include "clps/runtime/error.hpp"

namespace clps::nn {
namespace {

std::vector<int64_t> shapeOf(const LayerSpec& l) { return {l.kernel, l.kernel, l.cin, l.cout}; }

}  // namespace

void ModelFile::save(const std::filesystem::path& path) const {
  for (const auto* v : {&weights, optimiserState ? &*optimiserState : nullptr, averageWeights ? &*averageWeights : nullptr})
    if (v && v->size() != config.parameterCount())
      throw clps::Error("cannot save " + path.string() + ": " + std::to_string(v->size()) +
                        " values of a tensor set for a model of " + std::to_string(config.parameterCount()));
  SafetensorsWriter out;
  out.setMetadata("format", kFormat);
  out.setMetadata("version", std::to_string(kVersion));
  // Object names in the recipe come from the file system: bytes that are not UTF-8 become U+FFFD.
  auto text = [](const nlohmann::json& j) { return j.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace); };
  out.setMetadata("config", config.toJson().dump());
  out.setMetadata("step", std::to_string(step));
  out.setMetadata("samples_seen", std::to_string(samplesSeen));
  out.setMetadata("data_recipe", text(dataRecipe));
  out.setMetadata("training_state", text(trainingState));
  out.setMetadata("created_by", "clps");
  for (const auto& l : config.layers()) {
    out.add("weights/" + l.name, shapeOf(l), weights.data() + l.weightOffset, l.weightCount());
    if (optimiserState) out.add("optimizer/ms/" + l.name, shapeOf(l), optimiserState->data() + l.weightOffset, l.weightCount());
    if (averageWeights) out.add("average/" + l.name, shapeOf(l), averageWeights->data() + l.weightOffset, l.weightCount());
  }
  out.write(path);
}

ModelFile ModelFile::load(const std::filesystem::path& path, const ModelConfig* expected) {
  const SafetensorsFile file = SafetensorsFile::read(path);
  const std::string where = "model file " + path.string();
  auto meta = [&](const std::string& key) -> std::string {
    if (!file.metadata().count(key)) throw clps::Error(where + ": metadata has no \"" + key + "\" entry");
    return file.metadata().at(key);
  };
  if (meta("format") != kFormat)
    throw clps::Error(where + ": not a clps model (format \"" + meta("format") + "\", expected \"" + kFormat + "\")");
  if (meta("version") != std::to_string(kVersion))
    throw clps::Error(where + ": version " + meta("version") + " is not supported (this build reads version " +
                      std::to_string(kVersion) + ")");
  ModelFile m;
  try {
    m.config = ModelConfig::fromJson(nlohmann::json::parse(meta("config")));
    m.step = std::stoll(meta("step"));
    m.samplesSeen = std::stoll(meta("samples_seen"));
    m.dataRecipe = nlohmann::json::parse(meta("data_recipe"));
    m.trainingState = nlohmann::json::parse(meta("training_state"));
  } catch (const clps::Error& e) {
    throw clps::Error(where + ": " + e.what());
  } catch (const std::exception& e) {
    throw clps::Error(where + ": bad metadata: " + e.what());
  }
  if (expected && !(*expected == m.config))
    throw clps::Error(where + " holds a model with " + m.config.describe() + ", but " + expected->describe() +
                      " was asked for");
  m.weights.resize(m.config.parameterCount());
  const bool hasState = file.contains("optimizer/ms/" + m.config.layers().front().name);
  if (hasState) m.optimiserState.emplace(m.config.parameterCount());
  const bool hasAverage = file.contains("average/" + m.config.layers().front().name);
  if (hasAverage) m.averageWeights.emplace(m.config.parameterCount());
  // Weights that are not finite, or a layer that is all zero, give every pixel the same (corner)
  // normal without any error downstream: refused here, naming the tensor.
  for (const auto& l : m.config.layers()) {
    const std::string name = "weights/" + l.name;
    const auto w = file.floats(name, shapeOf(l));
    const auto bad = std::find_if(w.begin(), w.end(), [](float v) { return !std::isfinite(v); });
    if (bad != w.end())
      throw clps::Error(where + ": tensor \"" + name + "\" holds a NaN or infinity (element " +
                        std::to_string(bad - w.begin()) + ")");
    if (std::all_of(w.begin(), w.end(), [](float v) { return v == 0; }))
      throw clps::Error(where + ": tensor \"" + name + "\" is all zero (a degenerate model)");
    std::copy(w.begin(), w.end(), m.weights.begin() + l.weightOffset);
    if (hasState) {
      const auto s = file.floats("optimizer/ms/" + l.name, shapeOf(l));
      if (!std::all_of(s.begin(), s.end(), [](float v) { return std::isfinite(v) && v >= 0; }))
        throw clps::Error(where + ": tensor \"optimizer/ms/" + l.name + "\" holds a negative or non-finite mean square");
      std::copy(s.begin(), s.end(), m.optimiserState->begin() + l.weightOffset);
    }
    if (hasAverage) {
      const auto a = file.floats("average/" + l.name, shapeOf(l));
      if (!std::all_of(a.begin(), a.end(), [](float v) { return std::isfinite(v); }))
        throw clps::Error(where + ": tensor \"average/" + l.name + "\" holds a NaN or infinity");
      std::copy(a.begin(), a.end(), m.averageWeights->begin() + l.weightOffset);
    }
  }
  return m;
}

}  // namespace clps::nn
