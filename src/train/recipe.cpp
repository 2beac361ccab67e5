#include "clps/train/recipe.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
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
  nlohmann::json recipe = {{"source", "clps renderer (src/render), rendered on the fly"},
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
  if (d.meshes) {
    const auto& m = d.meshScenes;
    recipe["meshes"] = d.meshSources;
    recipe["mesh_names"] = d.meshes->names;
    if (d.validationMeshes) {
      recipe["validation_meshes"] = d.validationMeshSources;
      recipe["validation_mesh_names"] = d.validationMeshes->names;
    }
    recipe["mesh_share"] = d.meshShare;
    recipe["mesh_samples_per_scene"] = d.meshSamplesPerScene;
    recipe["mesh_lanes"] = d.meshLanes;
    recipe["mesh_scene"] = {{"objects", {m.minObjects, m.maxObjects}},
                            {"radius", {m.minRadius, m.maxRadius}},
                            {"backdrop_chance", m.backdropChance},
                            {"floor_chance", m.floorChance},
                            {"cell_pixels", {m.minCellPixels, m.maxCellPixels}},
                            {"max_sites", m.maxSites},
                            {"uniform_material_chance", m.uniformMaterialChance},
                            {"material_family", render::familyName(m.family)},
                            {"base_colour", {{"min", m.baseColour.min}, {"log_chance", m.baseColour.logChance}}},
                            {"pattern_chance", m.patternChance},
                            {"waves_chance", m.wavesChance},
                            {"bumps_chance", m.bumpsChance},
                            {"grooves_chance", m.groovesChance},
                            {"bounces", m.tracing.bounces},
                            {"paths_per_pixel", m.tracing.pathsPerPixel}};
    // Written only when set, so that the recipes of runs from before the filter still compare equal.
    if (m.tracing.indirectFilterRadius > 0) recipe["mesh_scene"]["indirect_filter_radius"] = m.tracing.indirectFilterRadius;
  }
  return recipe;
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

  // A number (T double) or an integer (T int) in [lo, hi].
  template <class T>
  void value(const std::string& key, T lo, T hi, T& target) {
    setters_[key] = [this, key, lo, hi, &target](const nlohmann::json& v) { target = checked(key, v, lo, hi); };
  }
  // [min, max] with lo <= min <= max <= hi.
  template <class T>
  void range(const std::string& key, T lo, T hi, T& min, T& max) {
    setters_[key] = [this, key, lo, hi, &min, &max](const nlohmann::json& v) {
      if (!v.is_array() || v.size() != 2) fail(key, "must be [min, max], got " + v.dump());
      const T a = checked(key, v[0], lo, hi), b = checked(key, v[1], lo, hi);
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
  void strings(const std::string& key, std::vector<std::string>& target) {
    setters_[key] = [this, key, &target](const nlohmann::json& v) {
      if (!v.is_array()) fail(key, "must be a list of strings, got " + v.dump());
      std::vector<std::string> out;
      for (const auto& e : v) {
        if (!e.is_string() || e.get<std::string>().empty()) fail(key, "must be a list of non-empty strings, got " + v.dump());
        out.push_back(e.get<std::string>());
      }
      target = out;
    };
  }
  void text(const std::string& key, std::function<void(const std::string&)> read) {
    setters_[key] = [this, key, read](const nlohmann::json& v) {
      if (!v.is_string()) fail(key, "must be a string, got " + v.dump());
      read(v.get<std::string>());
    };
  }
  // Written by dataRecipe for the record (derived from other keys), ignored when read back.
  void recorded(const std::string& key) {
    setters_[key] = [](const nlohmann::json&) {};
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
  double checked(const std::string& key, const nlohmann::json& v, double lo, double hi) const {
    if (!v.is_number() || !std::isfinite(v.get<double>()) || v.get<double>() < lo || v.get<double>() > hi) {
      std::ostringstream range;
      range << "must be a number from " << lo << " to " << hi << ", got " << v.dump();
      fail(key, range.str());
    }
    return v.get<double>();
  }
  int checked(const std::string& key, const nlohmann::json& v, int lo, int hi) const {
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
  r.range("max_light_angle_deg", 1.0, 90.0, a.minAngle, a.maxAngle);
  r.range("lights", 1, 100000, a.minLights, a.maxLights);
  r.value("sparse_chance", 0.0, 1.0, a.sparseChance);
  r.value("dense_min_lights", 1, 100000, a.denseMinLights);
  r.value("one_sided_chance", 0.0, 1.0, a.oneSidedChance);
  r.value("clustered_chance", 0.0, 1.0, a.clusteredChance);
  r.value("spread_chance", 0.0, 1.0, a.spreadChance);
  r.value("rotations", 1, 360, a.rotations);
  r.range("intensity_scale", 0.001, 1000.0, a.minScale, a.maxScale);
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
  r.value("scenes_per_block", 1, 4096, next.scenesPerBlock);
  r.value("samples_per_scene", 1, 1 << 20, next.samplesPerScene);
  r.value("scene_grid", render::SceneGenerator::kMinGridSize, 4096, s.gridSize);
  r.range("scene_lights", 1, 100000, s.minLights, s.maxLights);
  r.value("light_jitter_deg", 0.0, 90.0, s.lightJitterDegrees);
  r.value("light_intensity_max_ratio", 1.0, 1000000.0, s.maxIntensityRatio);
  r.object("calibration_error", [&](const nlohmann::json& v) {
    RecipeReader c(origin, "calibration_error.");
    c.value("direction_deg", 0.0, 90.0, s.calibrationDirectionDegrees);
    c.value("intensity", 0.0, 1.0, s.calibrationIntensity);
    c.read(v);
  });
  r.value("max_ambient", 0.0, 1.0, s.maxAmbient);
  r.boolean("noise", s.noise);
  r.range("exposure_level", 0.0001, 1.0, s.minExposureLevel, s.maxExposureLevel);
  r.value("exposure_probe_pixels", 1, 1 << 20, s.exposureProbePixels);
  r.value("eight_bit_chance", 0.0, 1.0, s.eightBitChance);
  r.object("base_colour", [&](const nlohmann::json& v) {
    RecipeReader c(origin, "base_colour.");
    c.value("min", 0.0001, 1.0, s.sampling.baseColour.min);
    c.value("log_chance", 0.0, 1.0, s.sampling.baseColour.logChance);
    c.read(v);
  });
  r.value("albedo_pattern_chance", 0.0, 1.0, s.sampling.patternChance);
  r.value("concave_chance", 0.0, 1.0, s.sampling.concaveChance);
  // Mesh scenes: which meshes (files or folders), their share and the scenes' recipe.
  std::vector<std::string> meshSources = next.meshSources, validationSources = next.validationMeshSources;
  r.strings("meshes", meshSources);
  r.strings("validation_meshes", validationSources);
  r.recorded("mesh_names");
  r.recorded("validation_mesh_names");
  r.value("mesh_share", 0.0, 1.0, next.meshShare);
  r.value("mesh_samples_per_scene", 1, 1 << 24, next.meshSamplesPerScene);
  r.value("mesh_lanes", 1, 1024, next.meshLanes);
  auto& ms = next.meshScenes;
  r.object("mesh_scene", [&](const nlohmann::json& v) {
    RecipeReader c(origin, "mesh_scene.");
    c.range("objects", 1, 16, ms.minObjects, ms.maxObjects);
    c.range("radius", 0.01, 100.0, ms.minRadius, ms.maxRadius);
    c.value("backdrop_chance", 0.0, 1.0, ms.backdropChance);
    c.value("floor_chance", 0.0, 1.0, ms.floorChance);
    c.range("cell_pixels", 0.1, 100000.0, ms.minCellPixels, ms.maxCellPixels);
    c.value("max_sites", 2, 1 << 20, ms.maxSites);
    c.value("uniform_material_chance", 0.0, 1.0, ms.uniformMaterialChance);
    c.text("material_family", [&](const std::string& name) {
      try {
        ms.family = render::parseMaterialFamily(name);
      } catch (const clps::Error& e) {
        c.fail("material_family", e.what());
      }
    });
    c.object("base_colour", [&](const nlohmann::json& b) {
      RecipeReader bc(origin, "mesh_scene.base_colour.");
      bc.value("min", 0.0001, 1.0, ms.baseColour.min);
      bc.value("log_chance", 0.0, 1.0, ms.baseColour.logChance);
      bc.read(b);
    });
    c.value("pattern_chance", 0.0, 1.0, ms.patternChance);
    c.value("waves_chance", 0.0, 1.0, ms.wavesChance);
    c.value("bumps_chance", 0.0, 1.0, ms.bumpsChance);
    c.value("grooves_chance", 0.0, 1.0, ms.groovesChance);
    c.value("bounces", 0, 64, ms.tracing.bounces);
    c.value("paths_per_pixel", 0, 4096, ms.tracing.pathsPerPixel);
    c.value("indirect_filter_radius", 0, 16, ms.tracing.indirectFilterRadius);
    c.read(v);
  });
  if (objectsOnDisk)  // objects on disk are not rendered: only the augmentation applies to them
    for (const auto& [key, unused] : recipe.items())
      if (r.knows(key) && !r.isRefused(key) && key != "augmentation")
        r.fail(key, "is a rendered scene's; training on objects on disk (--data) takes only \"augmentation\"");
  r.read(recipe);
  ms.gridSize = s.gridSize;
  if (next.meshSamplesPerScene % next.meshLanes != 0)
    r.fail("mesh_samples_per_scene", "must be a multiple of mesh_lanes (" + std::to_string(next.meshLanes) + "), got " +
                                         std::to_string(next.meshSamplesPerScene));
  // The meshes are loaded here, so that a recipe naming a bad mesh is refused before training.
  auto load = [&](const std::vector<std::string>& sources) {
    return std::make_shared<const render::MeshLibrary>(
        render::MeshLibrary::load(std::vector<std::filesystem::path>(sources.begin(), sources.end())));
  };
  if (meshSources != next.meshSources || (!next.meshes && !meshSources.empty())) {
    next.meshSources = meshSources;
    next.meshes = meshSources.empty() ? nullptr : load(meshSources);
  }
  if (validationSources != next.validationMeshSources || (!next.validationMeshes && !validationSources.empty())) {
    next.validationMeshSources = validationSources;
    next.validationMeshes = validationSources.empty() ? nullptr : load(validationSources);
  }
  if (next.meshes && next.validationMeshes)
    for (const auto& name : next.validationMeshes->names)
      if (std::find(next.meshes->names.begin(), next.meshes->names.end(), name) != next.meshes->names.end())
        r.fail("validation_meshes", "must not hold a training mesh, but both hold " + name);
  d = next;
}

nlohmann::json recipeOfModelFile(const nlohmann::json& stored) {
  nlohmann::json recipe = stored;
  for (const char* key : {"source", "seed", "w", "b", "objects"}) recipe.erase(key);
  return recipe;
}

}  // namespace clps::train
