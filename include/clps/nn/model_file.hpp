// The model weights file and training checkpoint: the safetensors layout (safetensors.hpp), so
// numpy and PyTorch read it directly.
//   tensors   weights/<layer>        float32 [kh][kw][Cin][Cout], one per layer of ModelConfig::layers()
//             optimizer/ms/<layer>   RMSprop's mean-square state, same shapes (checkpoints only)
//             average/<layer>        the moving average of the weights, same shapes (checkpoints of
//                                    a run that keeps one; its model files hold it as weights/)
//   metadata  format = "clps-model", version = "1", config = ModelConfig JSON, step, samples_seen,
//             data_recipe (JSON: how the training data was made), training_state (JSON: schedule
//             and data-stream position, validation history; checkpoints), created_by
// Written atomically. Loading checks the format, the version and every tensor's shape, and, when
// the caller expects a configuration, that the file's matches it: each problem is a clps::Error
// naming the file.
#pragma once

#include <filesystem>
#include <nlohmann/json.hpp>
#include <optional>
#include <vector>

#include "clps/nn/model_config.hpp"

namespace clps::nn {

struct ModelFile {
  static constexpr const char* kFormat = "clps-model";
  static constexpr int kVersion = 1;

  ModelConfig config;
  std::vector<float> weights;                       // dense, ModelConfig::layers() order
  std::optional<std::vector<float>> optimiserState;  // dense, same order (checkpoints)
  std::optional<std::vector<float>> averageWeights;  // dense, same order (checkpoints with a weight average)
  long long step = 0;
  long long samplesSeen = 0;
  nlohmann::json dataRecipe = nlohmann::json::object();
  nlohmann::json trainingState = nlohmann::json::object();

  void save(const std::filesystem::path& path) const;
  // `expected`: the configuration the caller will run; a file of another one is an error.
  static ModelFile load(const std::filesystem::path& path, const ModelConfig* expected = nullptr);
};

}  // namespace clps::nn
