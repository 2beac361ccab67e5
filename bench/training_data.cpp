// clps-bench training-data: samples/s of training as clps-train runs it (the batch pipeline on
// host threads beside the device's training step), for today's height-field scenes and for a
// recipe with mesh scenes, measured side by side: the two alternate in rounds of --steps steps
// (after each pipeline's warm-up, which renders its first scenes), so that other load on the
// machine falls on both alike. The ratio mesh / height-field is the figure to compare with 1.
#include <chrono>
#include <iostream>

#include "clps/cli/app.hpp"
#include "clps/nn/model_config.hpp"
#include "clps/nn/training_step.hpp"
#include "clps/render/pipeline.hpp"
#include "harness.hpp"

namespace clps::bench {
namespace {

struct Options {
  std::string device;
  std::vector<std::string> meshes;
  double meshShare = 0.5;
  int batch = 128, steps = 20, rounds = 3, threads = 2, w = 32;
};

struct Kind {
  std::string name;
  std::unique_ptr<render::BatchPipeline> pipeline;
  double seconds = 0, cpu = 0;
  int64_t samples = 0;
};

int run(const Options& o) {
  auto choice = chooseDevice(o.device);
  cl::Context ctx(choice.device);
  nn::ModelConfig model;
  model.w = o.w;
  nn::TrainingStep step(ctx, model, o.batch);
  step.net().setWeights(nn::glorotUniformInit(model, 1));
  render::PipelineConfig base;
  base.batchSize = o.batch;
  base.threads = o.threads;
  base.maps.w = o.w;
  render::PipelineConfig withMeshes = base;
  withMeshes.meshes = std::make_shared<const render::MeshLibrary>(
      render::MeshLibrary::load(std::vector<std::filesystem::path>(o.meshes.begin(), o.meshes.end())));
  withMeshes.meshShare = o.meshShare;
  std::vector<Kind> kinds(2);
  kinds[0].name = "height-field";
  kinds[1].name = "mesh";
  kinds[0].pipeline = std::make_unique<render::BatchPipeline>(base);
  kinds[1].pipeline = std::make_unique<render::BatchPipeline>(withMeshes);
  cl::Buffer input(ctx, static_cast<size_t>(o.batch) * base.maps.patchFloats() * sizeof(float));
  cl::Buffer normals(ctx, static_cast<size_t>(o.batch) * 3 * sizeof(float));
  render::Batch batch;
  auto trainOn = [&](Kind& k) {
    k.pipeline->next(batch);
    input.write(batch.maps);
    normals.write(batch.normals);
    step.run(input, normals, 1e-4f);
    ctx.finish();
  };
  for (auto& k : kinds) trainOn(k);  // warm-up: the first blocks (and pooled scenes)
  for (int round = 0; round < o.rounds; ++round)
    for (auto& k : kinds) {
      const auto t0 = std::chrono::steady_clock::now();
      const double cpu0 = processCpuSeconds();
      for (int s = 0; s < o.steps; ++s) trainOn(k);
      k.seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      k.cpu += processCpuSeconds() - cpu0;
      k.samples += static_cast<int64_t>(o.steps) * o.batch;
    }
  nlohmann::json out{{"benchmark", "training-data"}, {"device", deviceJson(choice.device)}, {"batch", o.batch},
                     {"w", o.w}, {"data_threads", o.threads}, {"mesh_share", o.meshShare},
                     {"meshes", withMeshes.meshes->names}, {"steps_per_round", o.steps}, {"rounds", o.rounds}};
  for (const auto& k : kinds)
    out["runs"].push_back({{"scenes", k.name}, {"samples", k.samples}, {"seconds", k.seconds},
                           {"samples_per_s", k.samples / k.seconds}, {"cpu_seconds", k.cpu}});
  out["mesh_over_height_field"] = (kinds[1].samples / kinds[1].seconds) / (kinds[0].samples / kinds[0].seconds);
  out["load_average_1min"] = loadAverage1min();
  return printResult(out);
}

void addOptions(CLI::App& sub, Options& o) {
  sub.add_option("--meshes", o.meshes, "mesh files or folders of them")->required();
  sub.add_option("--mesh-share", o.meshShare, "share of mesh scenes (default 0.5)");
  sub.add_option("--batch", o.batch, "batch size (default 128)");
  sub.add_option("--steps", o.steps, "steps per round (default 20)");
  sub.add_option("--rounds", o.rounds, "rounds of each kind (default 3)");
  sub.add_option("--data-threads", o.threads, "pipeline threads (default 2, as clps-train)");
  sub.add_option("--w", o.w, "observation-map size (default 32, the shipped model's)");
  clps::cli::addDeviceOption(sub, o.device);
}

}  // namespace

CLPS_BENCH_COMMAND(training_data,
                   commandOf<Options>("training-data",
                                      "training samples/s with height-field scenes and with mesh scenes, side by side",
                                      addOptions, run));

}  // namespace clps::bench
