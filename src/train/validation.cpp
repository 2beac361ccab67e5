#include "clps/train/validation.hpp"

#include <algorithm>
#include <cmath>
#include <thread>

#include "clps/nn/model_file.hpp"
#include "clps/runtime/error.hpp"

namespace clps::train {

double angularErrorDegrees(const float* a, const float* b) {
  const double na = std::sqrt(double(a[0]) * a[0] + double(a[1]) * a[1] + double(a[2]) * a[2]);
  const double nb = std::sqrt(double(b[0]) * b[0] + double(b[1]) * b[1] + double(b[2]) * b[2]);
  if (na == 0 || nb == 0) return 90.0;
  const double c = (double(a[0]) * b[0] + double(a[1]) * b[1] + double(a[2]) * b[2]) / (na * nb);
  return std::acos(std::clamp(c, -1.0, 1.0)) * 180.0 / M_PI;
}

ValidationSet::ValidationSet(const render::PipelineConfig& config, int count)
    : count_(count), patchFloats_(config.maps.patchFloats()) {
  if (count < 1) throw clps::Error("validation set: at least one sample is needed");
  maps_.resize(static_cast<size_t>(count) * patchFloats_);
  normals_.resize(static_cast<size_t>(count) * 3);
  // Each sample is a pure function of (config, index): split the indices over threads.
  const int threads = std::max(1, config.threads);
  const auto meshScenes = render::meshScenePoolFor(config);  // each pooled mesh scene rendered once
  std::vector<std::thread> pool;
  std::vector<std::exception_ptr> errors(static_cast<size_t>(threads));
  for (int t = 0; t < threads; ++t)
    pool.emplace_back([&, t] {
      try {
        for (int i = t; i < count; i += threads)
          render::BatchPipeline::sampleAt(config, i, maps_.data() + i * patchFloats_, normals_.data() + 3 * i,
                                          meshScenes.get());
      } catch (...) {
        errors[static_cast<size_t>(t)] = std::current_exception();
      }
    });
  for (auto& th : pool) th.join();
  for (const auto& e : errors)
    if (e) std::rethrow_exception(e);
}

double ValidationSet::meanAngularError(cl::Context& ctx, nn::UNet4d& net, nn::HeatmapDecoding decoding) const {
  const int batch = net.batch();
  if (net.inputCount() != static_cast<size_t>(batch) * patchFloats_)
    throw clps::Error("validation set: the network's input size differs from the set's samples");
  cl::Buffer input(ctx, net.inputCount() * sizeof(float));
  cl::Buffer predicted(ctx, static_cast<size_t>(batch) * 3 * sizeof(float));
  nn::HeatmapDecoder decoder(ctx, batch, net.config().w, decoding);
  std::vector<float> chunk(net.inputCount());
  double sum = 0;
  for (int start = 0; start < count_; start += batch) {
    const int n = std::min(batch, count_ - start);
    std::fill(chunk.begin(), chunk.end(), 0.0f);  // the last batch is padded with empty samples
    std::copy_n(maps_.begin() + start * patchFloats_, n * patchFloats_, chunk.begin());
    input.write(chunk);
    net.forward(input);
    decoder.decode(net.heatmap(), predicted);
    const auto normals = predicted.read<float>(static_cast<size_t>(batch) * 3);
    for (int i = 0; i < n; ++i) sum += angularErrorDegrees(&normals[3 * i], &normals_[3 * (start + i)]);
  }
  return sum / count_;
}

render::PipelineConfig validationConfig(uint64_t seed, const ps::MapGeometry& geometry, int threads) {
  auto config = render::PipelineConfig::validation(seed);
  config.maps = geometry;
  config.threads = threads;
  return config;
}

double validationErrorOfModel(cl::Context& ctx, const std::filesystem::path& model, uint64_t seed, int count,
                              int threads, nn::HeatmapDecoding decoding, int lights,
                              const render::PipelineConfig& meshesFrom) {
  const auto file = nn::ModelFile::load(model);
  auto config = render::PipelineConfig::withMeshValidation(
      validationConfig(seed, ps::MapGeometry{file.config.w, file.config.b}, threads), meshesFrom);
  if (lights != 0) config.augmentation.useAllLights();
  if (lights > 0) config.augmentation.minLights = config.augmentation.maxLights = lights;
  const ValidationSet set(config, count);
  nn::UNet4d net(ctx, file.config, std::min(count, 64), nn::UNet4d::Mode::Inference);
  net.setWeights(file.weights);
  return set.meanAngularError(ctx, net, decoding);
}

}  // namespace clps::train
