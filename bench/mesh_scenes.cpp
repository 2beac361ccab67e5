// clps-bench mesh-scenes: the cost of path-traced mesh scenes (clps::render::renderPooledScene):
// each scene drawn from the meshes given and rendered under all of its lights, as the training
// pipeline pools them; scenes/s and rays/s on one thread, per wall and per CPU second.
// --noise N: also the noise of the indirect light, per scene: the recipe's paths, with and
// without the indirect filter, against a reference of N paths per pixel under 3 lights.

#include <chrono>
#include <cmath>
#include <iostream>

#include "clps/render/mesh_samples.hpp"
#include "clps/render/samples.hpp"
#include "harness.hpp"

namespace clps::bench {
namespace {

struct Options {
  std::vector<std::string> meshes;
  int scenes = 4, grid = 64, minLights = 1000, maxLights = 1300, bounces = 2, paths = 2;
  uint64_t seed = 1;
  int noisePaths = 0, filterRadius = 2;
};

// How far the indirect light of `paths` paths per pixel (filter radius `radius`) is from a
// reference of `referencePaths`, relative to the indirect light and to the whole value.
nlohmann::json indirectNoise(const render::MeshScene& scene, const render::PathTracing& tracing, int referencePaths,
                             int radius) {
  const std::vector<render::Vec3> lights = {render::Vec3{0.3f, 0.2f, 0.93f}.normalized(),
                                            render::Vec3{-0.6f, 0.4f, 0.7f}.normalized(),
                                            render::Vec3{0.1f, -0.8f, 0.6f}.normalized()};
  const render::MeshSceneRenderer renderer(scene);
  render::PathTracing direct = tracing, reference = tracing;
  direct.bounces = 0;
  reference.pathsPerPixel = referencePaths;
  reference.indirectFilterRadius = 0;
  const auto d = renderer.render(lights, direct, 1), ref = renderer.render(lights, reference, 2);
  nlohmann::json out;
  for (int r : {0, radius}) {
    render::PathTracing t = tracing;
    t.indirectFilterRadius = r;
    const auto a = renderer.render(lights, t, 3);
    double indirect = 0, error = 0, value = 0;
    for (size_t i = 0; i < a.values.size(); ++i) {
      indirect += std::fabs(ref.values[i] - d.values[i]);
      error += std::fabs(a.values[i] - ref.values[i]);
      value += ref.values[i];
    }
    out["indirect_share_of_value"] = indirect / value;
    out[r == 0 ? "unfiltered" : "filtered"] = {{"radius", r}, {"error_over_indirect", error / indirect},
                                               {"error_over_value", error / value}};
  }
  return out;
}

int run(const Options& o) {
  std::vector<std::filesystem::path> sources(o.meshes.begin(), o.meshes.end());
  const auto library = render::MeshLibrary::load(sources);
  render::MeshSceneSampling sampling;
  sampling.gridSize = o.grid;
  sampling.tracing.bounces = o.bounces;
  sampling.tracing.pathsPerPixel = o.paths;
  nlohmann::json out, scenes = nlohmann::json::array();
  out["benchmark"] = "mesh-scenes";
  out["meshes"] = library.names;
  double seconds = 0, cpu = 0, rays = 0, lights = 0;
  for (int i = 0; i < o.scenes; ++i) {
    const double cpu0 = processCpuSeconds();
    const auto pooled = render::renderPooledScene(library, sampling, o.minLights, o.maxLights, 2,
                                                  render::hashSeed(o.seed, static_cast<uint64_t>(i)));
    const double c = processCpuSeconds() - cpu0;
    size_t covered = 0;
    for (auto m : pooled.render.mask) covered += m;
    nlohmann::json scene{{"seconds", pooled.seconds},  {"cpu_seconds", c},
                         {"rays", pooled.render.rays}, {"lights", pooled.lights.size()},
                         {"covered_pixels", covered},  {"candidates", pooled.candidates.size()}};
    if (o.noisePaths > 0) {
      render::Rng rng(render::hashSeed(o.seed + static_cast<uint64_t>(i), 0x6e01));
      scene["indirect_noise"] = indirectNoise(render::sampleMeshScene(rng, library, sampling), sampling.tracing,
                                              o.noisePaths, o.filterRadius);
    }
    scenes.push_back(scene);
    seconds += pooled.seconds, cpu += c, rays += static_cast<double>(pooled.render.rays);
    lights += static_cast<double>(pooled.lights.size());
  }
  out["grid"] = o.grid;
  out["bounces"] = o.bounces;
  out["paths_per_pixel"] = o.paths;
  out["scenes"] = scenes;
  out["scenes_per_s"] = o.scenes / seconds;
  out["scenes_per_cpu_s"] = o.scenes / cpu;
  out["rays_per_s"] = rays / seconds;
  out["mean_lights"] = lights / o.scenes;
  return printResult(out);
}

void addOptions(CLI::App& sub, Options& o) {
  sub.add_option("--meshes", o.meshes, "mesh files or folders of them")->required();
  sub.add_option("--scenes", o.scenes, "scenes to render (default 4)");
  sub.add_option("--grid", o.grid, "scene side in pixels (default 64)");
  sub.add_option("--min-lights", o.minLights, "lights per scene, at least (default 1000)");
  sub.add_option("--max-lights", o.maxLights, "lights per scene, at most (default 1300)");
  sub.add_option("--bounces", o.bounces, "indirect vertices per path (default 2)");
  sub.add_option("--paths", o.paths, "paths per pixel (default 2)");
  sub.add_option("--seed", o.seed, "first scene's seed (default 1)");
  sub.add_option("--noise", o.noisePaths, "also the indirect light's noise against this many paths (0: no)");
  sub.add_option("--filter-radius", o.filterRadius, "the indirect filter's radius --noise compares (default 2)");
}

}  // namespace

CLPS_BENCH_COMMAND(mesh_scenes,
                   commandOf<Options>("mesh-scenes", "scenes/s and rays/s of path-traced mesh scenes (one thread)",
                                      addOptions, run));

}  // namespace clps::bench
