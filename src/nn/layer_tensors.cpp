#include "clps/nn/layer_tensors.hpp"

#include "clps/runtime/error.hpp"

namespace clps::nn {
namespace {
std::vector<int64_t> shapeOf(const LayerSpec& layer) {
  const auto s = layer.weightShape();
  return {s.begin(), s.end()};
}
}  // namespace

std::vector<float> readLayerTensors(const SafetensorsFile& file, const ModelConfig& config, const std::string& prefix) {
  std::vector<float> flat(config.parameterCount());
  for (const auto& layer : config.layers()) {
    const auto values = file.floats(prefix + layer.name, shapeOf(layer));
    std::copy(values.begin(), values.end(), flat.begin() + static_cast<std::ptrdiff_t>(layer.weightOffset));
  }
  return flat;
}

void addLayerTensors(SafetensorsWriter& writer, const ModelConfig& config, const std::string& prefix,
                     const std::vector<float>& flat) {
  if (flat.size() != config.parameterCount())
    throw clps::Error("layer tensors: " + std::to_string(flat.size()) + " values for a model of " +
                      std::to_string(config.parameterCount()) + " parameters (" + config.describe() + ")");
  for (const auto& layer : config.layers())
    writer.add(prefix + layer.name, shapeOf(layer), flat.data() + layer.weightOffset, layer.weightCount());
}

}  // namespace clps::nn
