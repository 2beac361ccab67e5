// clps-bench train-step: samples/s of one whole training step of the network (forward, loss,
// backward, RMSprop) and of the forward pass alone, at the default configuration, with the FMA
// peak measured in the same run; --profile adds a per-op time breakdown.
#include <algorithm>
#include <iostream>
#include <random>

#include "clps/cli/app.hpp"
#include "clps/nn/training_step.hpp"
#include "harness.hpp"

namespace clps::bench {
namespace {

struct TrainStepOptions {
  std::string device;
  int batch = 128;
  double seconds = 5;
  bool profile = false;
  std::vector<std::string> conv{"auto"};
  nn::ModelConfig config;
};

int runTrainStep(const TrainStepOptions& o) {
  auto choice = cl::selectDevice(o.device);
  std::cerr << "device: [" << choice.device.index << "] " << choice.device.label() << " (" << choice.reason << ")\n";
  const Peak peak = [&] {
    cl::Context probe(choice.device);
    return measurePeak(probe, 0.5);
  }();
  // One context per --conv algorithm, run one after the other in this process.
  nlohmann::json runs = nlohmann::json::array();
  for (const std::string& conv : o.conv) {
  cl::Context ctx(choice.device, benchConvOverrides(conv));
  nn::TrainingStep step(ctx, o.config, o.batch);
  step.net().setWeights(nn::glorotUniformInit(o.config, 1));
  std::mt19937 rng(3);
  std::uniform_real_distribution<float> value(0.f, 1.f);
  std::vector<float> input(step.net().inputCount());
  for (auto& v : input) v = value(rng) < 0.3f ? value(rng) : 0.f;  // sparse, like real maps
  std::vector<float> normals;
  for (int i = 0; i < o.batch; ++i) normals.insert(normals.end(), {0.3f, -0.2f, 0.9327f});
  cl::Buffer dInput(ctx, input.size() * sizeof(float)), dNormals(ctx, normals.size() * sizeof(float));
  dInput.write(input);
  dNormals.write(normals);

  // CPU seconds per call beside the wall-clock medians (the warm-up call included): on a shared
  // machine the process's CPU time is what its neighbours disturb least.
  const double cpu0 = processCpuSeconds();
  const Timing train = timeIt([&] { step.run(dInput, dNormals, 1e-3f); ctx.finish(); }, 3, o.seconds);
  const double cpu1 = processCpuSeconds();
  const Timing fwd = timeIt([&] { step.net().forward(dInput); ctx.finish(); }, 3, o.seconds);
  const double cpu2 = processCpuSeconds();
  const double macs = o.config.macsPerSample();
  nlohmann::json j{{"conv", conv},
                   {"train_samples_per_s", o.batch / train.median},
                   {"train_step_ms_median", train.median * 1e3},
                   {"train_reps", train.reps},
                   {"forward_samples_per_s", o.batch / fwd.median},
                   {"forward_ms_median", fwd.median * 1e3},
                   {"train_cpu_ms_per_step", (cpu1 - cpu0) / (train.reps + 1) * 1e3},
                   {"forward_cpu_ms_per_call", (cpu2 - cpu1) / (fwd.reps + 1) * 1e3},
                   // a training step is about 3x the forward multiply-accumulates
                   {"train_gflops", 3 * 2 * macs * o.batch / train.median * 1e-9},
                   {"forward_gflops", 2 * macs * o.batch / fwd.median * 1e-9}};
  j["train_fraction_of_fma_peak"] = j["train_gflops"].get<double>() / peak.deviceFmaGflops;
  j["loss"] = step.lastLoss();
  if (o.profile) {
    step.net().setProfiling(true);
    step.run(dInput, dNormals, 1e-3f);
    ctx.finish();
    auto times = step.net().stepTimes();
    std::sort(times.begin(), times.end(), [](auto& a, auto& b) { return a.seconds > b.seconds; });
    nlohmann::json breakdown = nlohmann::json::array();
    for (const auto& t : times) breakdown.push_back({{"op", t.name}, {"ms", t.seconds * 1e3}});
    j["profile_one_step"] = breakdown;
    step.net().setProfiling(false);
  }
  std::cerr << "--conv " << conv << ": " << j["train_samples_per_s"].get<double>() << " samples/s\n";
  runs.push_back(j);
  }
  nlohmann::json out{{"benchmark", "train-step"},
                     {"device", deviceJson(choice.device)},
                     {"peak", peak.toJson()},
                     {"config", o.config.toJson()},
                     {"batch", o.batch},
                     {"flop_counting", "the direct algorithm's multiply-adds (3x the forward's): with Winograd "
                                       "the fraction of the FMA peak may exceed 1"},
                     {"runs", runs}};
  if (runs.size() > 1)
    out["train_samples_per_s_ratio_to_first"] = runs.back()["train_samples_per_s"].get<double>() /
                                                runs.front()["train_samples_per_s"].get<double>();
  std::cout << out.dump(2) << std::endl;
  return 0;
}

}  // namespace

CLPS_BENCH_COMMAND(train_step, "train-step", "samples/s of a whole training step and of the forward pass",
                   [](CLI::App& sub) -> std::function<int()> {
                     auto o = std::make_shared<TrainStepOptions>();
                     cli::addDeviceOption(sub, o->device);
                     sub.add_option("--batch", o->batch, "batch size")->check(CLI::PositiveNumber);
                     sub.add_option("--seconds", o->seconds, "minimum time per measurement");
                     sub.add_option("--w", o->config.w, "observation-map size");
                     sub.add_option("--f", o->config.f, "base channel count");
                     sub.add_flag("--profile", o->profile, "add a per-op breakdown of one step");
                     sub.add_option("--conv", o->conv,
                                    "3x3 convolution algorithms to time in turn: direct, winograd, auto, each optionally with "
                                    "kernel parameters after commas (auto,winograd.backward_weights_tile=4) "
                                    "(e.g. --conv direct winograd; ratio last / first)")
                         ->check(benchConvValidator());
                     return [o] { return runTrainStep(*o); };
                   });

}  // namespace clps::bench
