// The model keeps all weights in one flat buffer (ModelConfig::layers() gives each layer's
// offset); files store one tensor per layer, named <prefix><layer name>, shaped
// [kh][kw][Cin][Cout]. These two functions convert between the two, for the golden fixture
// ("weights/", "step0/grad/", "step0/weights_after/", ...) and for weights files and checkpoints.
#pragma once

#include <string>
#include <vector>

#include "clps/nn/model_config.hpp"
#include "clps/nn/safetensors.hpp"

namespace clps::nn {

// The flat buffer of every layer of `config`, read from tensors "<prefix><layer>". Throws
// clps::Error naming the file and the tensor when one is missing or has the wrong shape.
std::vector<float> readLayerTensors(const SafetensorsFile& file, const ModelConfig& config, const std::string& prefix);

// Adds one tensor "<prefix><layer>" per layer from the flat buffer (config.parameterCount() floats).
void addLayerTensors(SafetensorsWriter& writer, const ModelConfig& config, const std::string& prefix,
                     const std::vector<float>& flat);

}  // namespace clps::nn
