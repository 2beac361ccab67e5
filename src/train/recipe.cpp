#include "clps/train/recipe.hpp"

#include <cmath>
#include <functional>
#include <map>
#include <set>
#include <sstream>

#include "clps/runtime/error.hpp"

namespace clps::train {

nlohmann::json dataRecipe(const render::PipelineConfig& d) {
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

namespace {

// Reads one JSON object of a recipe: each known key has a setter that checks its value; a key
// without one is refused. Messages: "<origin>: recipe key '<path>' <what is wrong>".
class RecipeReader {
 public:
  RecipeReader(std::string origin, std::string prefix) : origin_(std::move(origin)), prefix_(std::move(prefix)) {}

  [[noreturn]] void fail(const std::string& key, const std::string& what) const {
    throw clps::Error(origin_ + ": recipe key '" + prefix_ + key + "' " + what);
  }

  void number(const std::string& key, double lo, double hi, double& target) {
    setters_[key] = [this, key, lo, hi, &target](const nlohmann::json& v) { target = checkedNumber(key, v, lo, hi); };
  }
  void integer(const std::string& key, int lo, int hi, int& target) {
    setters_[key] = [this, key, lo, hi, &target](const nlohmann::json& v) { target = checkedInteger(key, v, lo, hi); };
  }
  // [min, max] with lo <= min <= max <= hi.
  void numberRange(const std::string& key, double lo, double hi, double& min, double& max) {
    setters_[key] = [this, key, lo, hi, &min, &max](const nlohmann::json& v) {
      if (!v.is_array() || v.size() != 2) fail(key, "must be [min, max], got " + v.dump());
      const double a = checkedNumber(key, v[0], lo, hi), b = checkedNumber(key, v[1], lo, hi);
      if (a > b) fail(key, "must have min <= max, got " + v.dump());
      min = a;
      max = b;
    };
  }
  void integerRange(const std::string& key, int lo, int hi, int& min, int& max) {
    setters_[key] = [this, key, lo, hi, &min, &max](const nlohmann::json& v) {
      if (!v.is_array() || v.size() != 2) fail(key, "must be [min, max], got " + v.dump());
      const int a = checkedInteger(key, v[0], lo, hi), b = checkedInteger(key, v[1], lo, hi);
      if (a > b) fail(key, "must have min <= max, got " + v.dump());
      min = a;
      max = b;
    };
  }
  void boolean(const std::string& key, bool& target) {
    setters_[key] = [this, key, &target](const nlohmann::json& v) {
      if (!v.is_boolean()) fail(key, "must be true or false, got " + v.dump());
      target = v.get<bool>();
    };
  }
  void object(const std::string& key, std::function<void(const nlohmann::json&)> read) {
    setters_[key] = [this, key, read](const nlohmann::json& v) {
      if (!v.is_object()) fail(key, "must be an object, got " + v.dump());
      read(v);
    };
  }
  void refused(const std::string& key, const std::string& why) {
    refused_.insert(key);
    setters_[key] = [this, key, why](const nlohmann::json&) { fail(key, why); };
  }

  void read(const nlohmann::json& recipe) const {
    for (const auto& [key, value] : recipe.items()) {
      const auto it = setters_.find(key);
      if (it == setters_.end()) {
        std::ostringstream known;
        for (const auto& [name, unused] : setters_)
          if (!isRefused(name)) known << (known.tellp() ? ", " : "") << name;
        fail(key, "is unknown (known here: " + known.str() + ")");
      }
      it->second(value);
    }
  }

  bool knows(const std::string& key) const { return setters_.count(key) > 0; }
  bool isRefused(const std::string& key) const { return refused_.count(key) > 0; }

 private:
  double checkedNumber(const std::string& key, const nlohmann::json& v, double lo, double hi) const {
    if (!v.is_number() || !std::isfinite(v.get<double>()) || v.get<double>() < lo || v.get<double>() > hi) {
      std::ostringstream range;
      range << "must be a number from " << lo << " to " << hi << ", got " << v.dump();
      fail(key, range.str());
    }
    return v.get<double>();
  }
  int checkedInteger(const std::string& key, const nlohmann::json& v, int lo, int hi) const {
    if (!v.is_number_integer() || v.get<int64_t>() < lo || v.get<int64_t>() > hi)
      fail(key, "must be an integer from " + std::to_string(lo) + " to " + std::to_string(hi) + ", got " + v.dump());
    return static_cast<int>(v.get<int64_t>());
  }

  std::string origin_, prefix_;
  std::map<std::string, std::function<void(const nlohmann::json&)>> setters_;
  std::set<std::string> refused_;
};

void readAugmentation(const nlohmann::json& recipe, render::Augmentation& a, const std::string& origin) {
  RecipeReader r(origin, "augmentation.");
  r.numberRange("max_light_angle_deg", 1, 90, a.minAngle, a.maxAngle);
  r.integerRange("lights", 1, 100000, a.minLights, a.maxLights);
  r.number("sparse_chance", 0, 1, a.sparseChance);
  r.integer("dense_min_lights", 1, 100000, a.denseMinLights);
  r.number("one_sided_chance", 0, 1, a.oneSidedChance);
  r.number("clustered_chance", 0, 1, a.clusteredChance);
  r.number("spread_chance", 0, 1, a.spreadChance);
  r.integer("rotations", 1, 360, a.rotations);
  r.numberRange("intensity_scale", 1e-3, 1e3, a.minScale, a.maxScale);
  r.read(recipe);
  // One draw picks one-sided below oneSidedChance, clustered below the sum of the two.
  if (a.oneSidedChance + a.clusteredChance > 1)
    r.fail("one_sided_chance", "and augmentation.clustered_chance must add up to at most 1, got " +
                                   std::to_string(a.oneSidedChance) + " + " + std::to_string(a.clusteredChance));
}

}  // namespace

void applyRecipe(const nlohmann::json& recipe, render::PipelineConfig& d, const std::string& origin,
                 bool objectsOnDisk) {
  if (!recipe.is_object()) throw clps::Error(origin + ": a recipe must be a JSON object, got " + recipe.dump());
  RecipeReader r(origin, "");
  r.refused("source", "is not set by a recipe (rendered scenes, or --data)");
  r.refused("seed", "is not set by a recipe (--seed)");
  r.refused("w", "is not set by a recipe (the model's --w)");
  r.refused("b", "is not set by a recipe (the model's --b)");
  // Read into a copy, so that a refused recipe leaves `d` as it was.
  render::PipelineConfig next = d;
  r.object("augmentation", [&](const nlohmann::json& v) { readAugmentation(v, next.augmentation, origin); });
  auto& s = next.scenes;
  r.integer("scenes_per_block", 1, 4096, next.scenesPerBlock);
  r.integer("samples_per_scene", 1, 1 << 20, next.samplesPerScene);
  r.integer("scene_grid", render::SceneGenerator::kMinGridSize, 4096, s.gridSize);
  r.integerRange("scene_lights", 1, 100000, s.minLights, s.maxLights);
  r.number("light_jitter_deg", 0, 90, s.lightJitterDegrees);
  r.number("light_intensity_max_ratio", 1, 1e6, s.maxIntensityRatio);
  r.object("calibration_error", [&](const nlohmann::json& v) {
    RecipeReader c(origin, "calibration_error.");
    c.number("direction_deg", 0, 90, s.calibrationDirectionDegrees);
    c.number("intensity", 0, 1, s.calibrationIntensity);
    c.read(v);
  });
  r.number("max_ambient", 0, 1, s.maxAmbient);
  r.boolean("noise", s.noise);
  r.numberRange("exposure_level", 1e-4, 1, s.minExposureLevel, s.maxExposureLevel);
  r.integer("exposure_probe_pixels", 1, 1 << 20, s.exposureProbePixels);
  r.number("eight_bit_chance", 0, 1, s.eightBitChance);
  r.object("base_colour", [&](const nlohmann::json& v) {
    RecipeReader c(origin, "base_colour.");
    c.number("min", 1e-4, 1, s.sampling.baseColour.min);
    c.number("log_chance", 0, 1, s.sampling.baseColour.logChance);
    c.read(v);
  });
  r.number("albedo_pattern_chance", 0, 1, s.sampling.patternChance);
  r.number("concave_chance", 0, 1, s.sampling.concaveChance);
  if (objectsOnDisk)  // objects on disk are not rendered: only the augmentation applies to them
    for (const auto& [key, unused] : recipe.items())
      if (r.knows(key) && !r.isRefused(key) && key != "augmentation")
        r.fail(key, "is a rendered scene's; training on objects on disk (--data) takes only \"augmentation\"");
  r.read(recipe);
  d = next;
}

nlohmann::json recipeOfModelFile(const nlohmann::json& stored) {
  nlohmann::json recipe = stored;
  for (const char* key : {"source", "seed", "w", "b", "objects"}) recipe.erase(key);
  return recipe;
}

}  // namespace clps::train
