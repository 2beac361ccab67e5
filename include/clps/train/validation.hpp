// A validation set held apart from training: samples from the renderer's validation stream
// (seeds disjoint from training), kept on the host, evaluated through the network in batches of
// the network's size and decoded into normals; the figure is the mean angular error in degrees.
#pragma once

#include <cstdint>
#include <filesystem>
#include <vector>

#include "clps/nn/heatmap.hpp"
#include "clps/nn/unet4d.hpp"
#include "clps/render/pipeline.hpp"

namespace clps::train {

// The pipeline configuration of the validation set: the validation stream of `seed` (the
// renderer's default data recipe) for maps of `geometry`, rendered on `threads` host threads.
// One definition for the trainer and validationErrorOfModel, so their figures agree.
render::PipelineConfig validationConfig(uint64_t seed, const ps::MapGeometry& geometry, int threads);

class ValidationSet {
 public:
  // `count` samples of `config` (its validation stream), computed on `threads` host threads.
  ValidationSet(const render::PipelineConfig& config, int count);
  int size() const { return count_; }
  // Mean angular error (degrees) of `net` on the set. Overwrites the net's activations.
  double meanAngularError(cl::Context& ctx, nn::UNet4d& net,
                          nn::HeatmapDecoding decoding = nn::HeatmapDecoding::CentreOfMass) const;

 private:
  int count_;
  size_t patchFloats_;
  std::vector<float> maps_, normals_;
};

// The validation error of a trained model (clps-train --evaluate): its configuration's validation
// set of the rendered stream `seed` (the training run's; the renderer's default data recipe),
// `count` samples on `threads` host threads, decoded with `decoding`. `lights` > 0: each sample
// sees a random subset of that many of its scene's lights (below 90 degrees) instead of all of
// them (the validation setting), e.g. to look at sparse captures such as 17 lights.
// With `meshesFrom`'s validation meshes (and share), the set holds their mesh scenes as a
// training run's does (PipelineConfig::withMeshValidation); share 1: mesh scenes only.
double validationErrorOfModel(cl::Context& ctx, const std::filesystem::path& model, uint64_t seed, int count,
                              int threads, nn::HeatmapDecoding decoding, int lights = 0,
                              const render::PipelineConfig& meshesFrom = {});

// Angle in degrees between two 3-vectors (normalised here).
double angularErrorDegrees(const float* a, const float* b);

}  // namespace clps::train
