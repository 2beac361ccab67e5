// The data recipe as JSON (clps-train --recipe, model files' data_recipe): what a recipe sets,
// what it leaves, and how a bad one is refused.
#include <gtest/gtest.h>

#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "clps/runtime/error.hpp"
#include "clps/train/recipe.hpp"

using namespace clps;
using nlohmann::json;

namespace {

// The message of applyRecipe's refusal, "" when it accepts.
std::string refusal(const json& recipe, render::PipelineConfig& d, bool objectsOnDisk = false) {
  try {
    train::applyRecipe(recipe, d, "my-recipe.json", objectsOnDisk);
  } catch (const clps::Error& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST(RecipeJson, AModelFilesRecipeSetsEveryFieldItStores) {
  render::PipelineConfig changed;
  changed.scenesPerBlock = 4;
  changed.samplesPerScene = 16;
  auto& s = changed.scenes;
  s.gridSize = 48;
  s.minLights = 500;
  s.maxLights = 600;
  s.lightJitterDegrees = 1;
  s.maxIntensityRatio = 3;
  s.calibrationDirectionDegrees = 0.5;
  s.calibrationIntensity = 0.01;
  s.maxAmbient = 0.02;
  s.noise = false;
  s.minExposureLevel = 0.2;
  s.maxExposureLevel = 0.9;
  s.exposureProbePixels = 12;
  s.eightBitChance = 0.1;
  s.sampling.baseColour.min = 0.1;
  s.sampling.baseColour.logChance = 0.05;
  s.sampling.patternChance = 0.5;
  s.sampling.concaveChance = 0.125;
  auto& a = changed.augmentation;
  a.minAngle = 30;
  a.maxAngle = 80;
  a.minLights = 10;
  a.maxLights = 500;
  a.sparseChance = 0.25;
  a.denseMinLights = 40;
  a.oneSidedChance = 0.3;
  a.clusteredChance = 0.2;
  a.spreadChance = 0.6;
  a.rotations = 4;
  a.minScale = 0.25;
  a.maxScale = 4;
  const json stored = train::dataRecipe(changed);

  render::PipelineConfig d;  // the defaults, which differ in every field above
  const json defaults = train::dataRecipe(d), recipe = train::recipeOfModelFile(stored);
  for (const auto& [key, value] : recipe.items())
    EXPECT_NE(defaults[key], value) << key << " is not a change, so the test would not see it";
  train::applyRecipe(recipe, d, "model.safetensors", false);
  EXPECT_EQ(train::dataRecipe(d), stored);
}

TEST(RecipeJson, APartialRecipeChangesOnlyWhatItNames) {
  render::PipelineConfig d;
  json expected = train::dataRecipe(d);
  train::applyRecipe(json::parse(R"({"augmentation": {"sparse_chance": 0}, "concave_chance": 0.5})"), d, "r.json", false);
  expected["augmentation"]["sparse_chance"] = 0.0;
  expected["concave_chance"] = 0.5;
  EXPECT_EQ(train::dataRecipe(d), expected);
  EXPECT_EQ(d.augmentation.sparseChance, 0.0);
  EXPECT_EQ(d.scenes.sampling.concaveChance, 0.5);
}

TEST(RecipeJson, ABadRecipeIsRefusedNamingTheFileAndTheKeyAndChangesNothing) {
  const render::PipelineConfig defaults;
  const json before = train::dataRecipe(defaults);
  const std::pair<const char*, const char*> cases[] = {
      {R"({"concave_chance": 0.5, "concave_chanse": 0.5})", "recipe key 'concave_chanse' is unknown"},
      {R"({"augmentation": {"sparse": 1}})", "recipe key 'augmentation.sparse' is unknown"},
      {R"({"eight_bit_chance": 1.5})", "recipe key 'eight_bit_chance' must be a number from 0 to 1, got 1.5"},
      {R"({"eight_bit_chance": "half"})", "recipe key 'eight_bit_chance' must be a number from 0 to 1, got \"half\""},
      {R"({"exposure_level": [0.5, 0.1]})", "recipe key 'exposure_level' must have min <= max, got [0.5,0.1]"},
      {R"({"exposure_level": 0.5})", "recipe key 'exposure_level' must be [min, max], got 0.5"},
      {R"({"scene_grid": 8})", "recipe key 'scene_grid' must be an integer from 19 to 4096, got 8"},
      {R"({"augmentation": {"rotations": 2.5}})", "recipe key 'augmentation.rotations' must be an integer from 1 to 360"},
      {R"({"noise": 1})", "recipe key 'noise' must be true or false, got 1"},
      {R"({"base_colour": {"min": 0}})", "recipe key 'base_colour.min' must be a number from 0.0001 to 1, got 0"},
      {R"({"augmentation": {"one_sided_chance": 0.7, "clustered_chance": 0.5}})",
       "recipe key 'augmentation.one_sided_chance' and augmentation.clustered_chance must add up to at most 1"},
      {R"({"seed": 3})", "recipe key 'seed' is not set by a recipe (--seed)"},
      {R"({"w": 32})", "recipe key 'w' is not set by a recipe (the model's --w)"},
      {R"({"augmentation": 0.5})", "recipe key 'augmentation' must be an object, got 0.5"},
      {R"([1, 2])", "a recipe must be a JSON object, got [1,2]"},
  };
  for (const auto& [text, expected] : cases) {
    render::PipelineConfig d;
    const std::string message = refusal(json::parse(text), d);
    EXPECT_NE(message.find("my-recipe.json: "), std::string::npos) << text << ": " << message;
    EXPECT_NE(message.find(expected), std::string::npos) << text << ": " << message;
    EXPECT_EQ(train::dataRecipe(d), before) << text << " changed the configuration before it was refused";
  }
}

TEST(RecipeJson, ObjectsOnDiskTakeOnlyTheAugmentation) {
  render::PipelineConfig d;
  EXPECT_EQ(refusal(json::parse(R"({"augmentation": {"lights": [10, 96]}})"), d, true), "");
  EXPECT_EQ(d.augmentation.minLights, 10);
  EXPECT_EQ(d.augmentation.maxLights, 96);
  const std::string message = refusal(json::parse(R"({"eight_bit_chance": 0})"), d, true);
  EXPECT_NE(message.find("my-recipe.json: recipe key 'eight_bit_chance' is a rendered scene's; training on objects on "
                         "disk (--data) takes only \"augmentation\""),
            std::string::npos)
      << message;
  EXPECT_EQ(d.scenes.eightBitChance, render::SceneGenerator{}.eightBitChance);
}

namespace {

// A closed tetrahedron as an OBJ file in `folder`.
std::string writeTetrahedron(const std::filesystem::path& folder, const std::string& name) {
  std::filesystem::create_directories(folder);
  const auto file = folder / name;
  std::ofstream(file) << "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n";
  return file.string();
}

}  // namespace

TEST(RecipeJson, MeshScenesRoundTripThroughTheModelFilesRecipe) {
  const auto folder = std::filesystem::temp_directory_path() / ("clps-recipe-meshes-" + std::to_string(getpid()));
  const std::string train = writeTetrahedron(folder, "a.obj"), held = writeTetrahedron(folder, "b.obj");
  render::PipelineConfig d;
  ASSERT_EQ(refusal(json{{"meshes", {train}}, {"validation_meshes", {held}}, {"mesh_share", 0.25},
                         {"mesh_scene", {{"objects", {2, 2}}, {"bounces", 1}, {"material_family", "metallic"}}}},
                    d),
            "");
  ASSERT_TRUE(d.meshes);
  EXPECT_EQ(d.meshes->names, std::vector<std::string>{"a.obj"});
  EXPECT_EQ(d.validationMeshes->names, std::vector<std::string>{"b.obj"});
  EXPECT_EQ(d.meshScenes.minObjects, 2);
  EXPECT_EQ(d.meshScenes.tracing.bounces, 1);
  EXPECT_EQ(d.meshScenes.family, render::MaterialFamily::Metallic);
  EXPECT_EQ(d.meshSlotsPerBlock(), 2);  // 0.25 of 8 scenes
  // What a model file stores reads back to the same configuration (what a resume relies on).
  const json stored = train::dataRecipe(d);
  EXPECT_EQ(stored["mesh_names"], json({"a.obj"}));
  render::PipelineConfig again;
  ASSERT_EQ(refusal(train::recipeOfModelFile(stored), again), "");
  EXPECT_EQ(train::dataRecipe(again), stored);
  std::filesystem::remove_all(folder);
}

TEST(RecipeJson, BadMeshesAreRefusedNamingTheFile) {
  const auto folder = std::filesystem::temp_directory_path() / ("clps-recipe-bad-meshes-" + std::to_string(getpid()));
  const std::string good = writeTetrahedron(folder, "good.obj");
  std::ofstream(folder / "empty.obj") << "";
  std::ofstream(folder / "nan.obj") << "v 0 0 0\nv nan 0 0\nv 0 1 0\nf 1 2 3\n";
  std::ofstream(folder / "flat.obj") << "v 0 0 0\nv 1 0 0\nv 2 0 0\nf 1 2 3\n";
  const std::pair<json, std::string> cases[] = {
      {json{{"meshes", {(folder / "missing.obj").string()}}}, (folder / "missing.obj").string()},
      {json{{"meshes", {(folder / "empty.obj").string()}}}, (folder / "empty.obj").string()},
      {json{{"meshes", {(folder / "nan.obj").string()}}}, "non-finite"},
      {json{{"meshes", {(folder / "flat.obj").string()}}}, "degenerate"},
      {json{{"meshes", {good}}, {"validation_meshes", {good}}}, "must not hold a training mesh, but both hold good.obj"},
      {json{{"meshes", "good.obj"}}, "recipe key 'meshes' must be a list of strings"},
      {json{{"meshes", {good}}, {"mesh_samples_per_scene", 100}, {"mesh_lanes", 8}}, "must be a multiple of mesh_lanes"},
      {json{{"mesh_scene", {{"bounces", -1}}}}, "recipe key 'mesh_scene.bounces' must be an integer from 0 to 64"},
  };
  const json before = train::dataRecipe(render::PipelineConfig{});
  for (const auto& [recipe, expected] : cases) {
    render::PipelineConfig d;
    const std::string message = refusal(recipe, d);
    EXPECT_NE(message.find(expected), std::string::npos) << recipe.dump() << ": " << message;
    EXPECT_EQ(train::dataRecipe(d), before) << recipe.dump() << " changed the configuration before it was refused";
  }
  std::filesystem::remove_all(folder);
}
