// clps-bench pipeline: samples per second of the rendered training-data pipeline
// (clps::render::BatchPipeline), for each requested number of worker threads, measured as the
// consumer sees it (batches taken from the queue per second of wall time, after a warm-up batch),
// and per second of process CPU time (samples_per_cpu_s: robust to other load on the machine).
// With --meshes, each thread count is measured twice, side by side: today's height-field scenes
// only ("scenes": "height-field") and with --mesh-share of the scenes path-traced from the
// meshes ("mesh"), after a warm-up that renders the first pooled mesh scenes.

#include <chrono>
#include <iostream>
#include <thread>

#include "clps/render/pipeline.hpp"
#include "harness.hpp"

namespace clps::bench {
namespace {

struct Options {
  std::vector<int> threads{1, 2};
  double seconds = 10;
  int batch = 32, w = 48, b = 5;
  uint64_t seed = 1;
  std::vector<std::string> meshes;
  double meshShare = 0.5;
  int meshSamplesPerScene = 1000;
};

nlohmann::json measure(const Options& o, int threads, std::shared_ptr<const render::MeshLibrary> meshes) {
  render::PipelineConfig config;
  config.meshes = meshes;
  config.meshShare = meshes ? o.meshShare : 0;
  config.meshSamplesPerScene = o.meshSamplesPerScene;
  config.seed = o.seed;
  config.threads = threads;
  config.batchSize = o.batch;
  config.maps.w = o.w;
  config.maps.b = o.b;
  render::BatchPipeline pipeline(config);
  render::Batch batch;
  pipeline.next(batch);  // warm-up: the first block
  const auto t0 = std::chrono::steady_clock::now();
  const double cpu0 = processCpuSeconds();
  int batches = 0;
  double elapsed = 0;
  do {
    pipeline.next(batch);
    ++batches;
    elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  } while (elapsed < o.seconds);
  const double samples = static_cast<double>(batches) * o.batch;
  const double cpu = processCpuSeconds() - cpu0;
  return {{"scenes", meshes ? "mesh" : "height-field"},
          {"mesh_share", config.meshShare},
          {"threads", threads},
          {"batches", batches},
          {"samples", samples},
          {"seconds", elapsed},
          {"samples_per_s", samples / elapsed},
          {"cpu_seconds", cpu},
          {"samples_per_cpu_s", samples / cpu},
          {"load_average_1min", loadAverage1min()},
          {"mb_per_s", samples * config.maps.patchFloats() * 4 / elapsed / 1e6}};
}

int run(const Options& o) {
  nlohmann::json out;
  out["benchmark"] = "pipeline";
  out["w"] = o.w;
  out["b"] = o.b;
  out["batch"] = o.batch;
  out["hardware_threads"] = std::thread::hardware_concurrency();
  std::shared_ptr<const render::MeshLibrary> meshes;
  if (!o.meshes.empty())
    meshes = std::make_shared<const render::MeshLibrary>(
        render::MeshLibrary::load(std::vector<std::filesystem::path>(o.meshes.begin(), o.meshes.end())));
  for (int t : o.threads) {
    out["runs"].push_back(measure(o, t, nullptr));
    if (meshes) out["runs"].push_back(measure(o, t, meshes));
  }
  return printResult(out);
}

void addOptions(CLI::App& sub, Options& o) {
  sub.add_option("--threads", o.threads, "worker thread counts to measure (default 1 2)");
  sub.add_option("--seconds", o.seconds, "measuring time per thread count (default 10)");
  sub.add_option("--batch", o.batch, "batch size (default 32)");
  sub.add_option("--w", o.w, "observation map side (default 48)");
  sub.add_option("--b", o.b, "spatial patch side (default 5)");
  sub.add_option("--seed", o.seed, "stream seed (default 1)");
  sub.add_option("--meshes", o.meshes, "also measure with mesh scenes from these files or folders");
  sub.add_option("--mesh-share", o.meshShare, "share of mesh scenes in that run (default 0.5)");
  sub.add_option("--mesh-samples-per-scene", o.meshSamplesPerScene, "samples cut from each mesh scene (default 1000)");
}

}  // namespace

CLPS_BENCH_COMMAND(pipeline,
                   commandOf<Options>("pipeline", "samples/s of the rendered training-data pipeline (host threads)",
                                      addOptions, run));

}  // namespace clps::bench
