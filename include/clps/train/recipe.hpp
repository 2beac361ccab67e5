// The training data's recipe as JSON: what model files store (data_recipe) and what
// `clps-train --recipe FILE` reads, so that a run can train on another recipe than the
// renderer's defaults (one change at a time, for the comparisons in docs/training.md) and a
// resume continues on the recipe its checkpoint was trained on.
#pragma once

#include <string>

#include <nlohmann/json.hpp>

#include "clps/render/pipeline.hpp"

namespace clps::train {

// The recipe of `data`'s training samples, as stored in model files: the rendered scenes' and the
// augmentation's parameters (or, for objects on disk, their names and the augmentation), with the
// stream's seed and the maps' w and b.
nlohmann::json dataRecipe(const render::PipelineConfig& data);

// Sets the fields of `data` that `recipe` names: any part of dataRecipe()'s object, keys as
// there ("augmentation" a nested object of its own keys); the others keep their values. For
// training on objects on disk (`objectsOnDisk`: --data) only "augmentation" applies. The stream's seed and the maps'
// w and b are the run's (--seed, the model), and "source" says where samples come from, so a
// recipe that names them is refused, as is an unknown key or a value out of its range.
// Errors (clps::Error) begin with `origin` (the file the recipe came from) and name the key.
// Nothing is changed when the recipe is refused.
void applyRecipe(const nlohmann::json& recipe, render::PipelineConfig& data, const std::string& origin,
                 bool objectsOnDisk);

// A model file's data_recipe without what applyRecipe refuses (source, seed, w, b, objects):
// the part a resume applies.
nlohmann::json recipeOfModelFile(const nlohmann::json& storedRecipe);

}  // namespace clps::train
