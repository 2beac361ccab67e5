// clps-bench data-parallel (a build with MPI; run it under mpirun): the cost of summing the
// gradients over the ranks per step (the rank-order sum clps-train uses, and MPI_Allreduce for
// comparison) for the network's parameters, and the samples/s of whole data-parallel steps
// (each rank's slice: forward, loss, backward; the sum; the RMSprop update) at a global batch.
// Compare `mpirun -np 1` with `mpirun -np 2` side by side (docs/training.md).
#include <algorithm>
#include <iostream>
#include <random>

#include "clps/cli/app.hpp"
#include "clps/nn/training_step.hpp"
#include "clps/train/mpi_world.hpp"
#include "harness.hpp"

namespace clps::bench {
namespace {

struct DataParallelOptions {
  std::string device;
  int batch = 16;  // global
  double seconds = 10;
  int sumReps = 200;
  nn::ModelConfig config;
};

int runDataParallel(const DataParallelOptions& o) {
  int argc = 0;
  char** argv = nullptr;
  train::MpiWorld world(&argc, &argv);
  world.shareCpuCores();
  if (o.batch % world.size() != 0)
    throw clps::Error("--batch " + std::to_string(o.batch) + " is not divisible by the " + std::to_string(world.size()) + " ranks");
  const int local = o.batch / world.size();
  auto choice = cl::selectDeviceForRank(o.device, world.localRank(), world.localSize());
  cl::Context ctx(choice.device);

  nn::TrainingStep step(ctx, o.config, local);
  step.net().setWeights(nn::glorotUniformInit(o.config, 1));
  std::mt19937 rng(3 + world.rank());
  std::uniform_real_distribution<float> value(0.f, 1.f);
  std::vector<float> input(step.net().inputCount());
  for (auto& v : input) v = value(rng) < 0.3f ? value(rng) : 0.f;  // sparse, like real maps
  std::vector<float> normals;
  for (int i = 0; i < local; ++i) normals.insert(normals.end(), {0.3f, -0.2f, 0.9327f});
  cl::Buffer dInput(ctx, input.size() * sizeof(float)), dNormals(ctx, normals.size() * sizeof(float));
  dInput.write(input);
  dNormals.write(normals);

  // What a step of clps-train sums: the gradients, the loss and the failure flag.
  const size_t params = step.net().deviceParameterCount();
  std::vector<float> sums(params + 2, 1.0f);
  // A fixed number of repetitions (timeIt's count, chosen by time, could differ between ranks and
  // pair one rank's sum with another's barrier), each started together (barrier) so that the time
  // is the collective's, not the wait for a slower rank; the median over the repetitions.
  auto collective = [&](const std::function<void()>& fn) {
    std::vector<double> times;
    for (int i = 0; i < o.sumReps + 1; ++i) {
      world.barrier();
      const auto t = std::chrono::steady_clock::now();
      fn();
      if (i > 0) times.push_back(std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count());
    }
    std::sort(times.begin(), times.end());
    Timing r;
    r.reps = o.sumReps;
    r.min = times.front();
    r.median = times[times.size() / 2];
    return r;
  };
  const Timing rankOrder = collective([&] { world.sumInRankOrder(sums); });
  const Timing allreduce = collective([&] { world.allreduceSum(sums); });
  const Timing barrier = collective([] {});
  // Whole steps; every rank runs the same number (timeIt's count could differ between ranks and
  // leave one waiting in a sum): rank 0's count is agreed first with a short run.
  auto oneStep = [&] {
    step.computeGradients(dInput, dNormals);
    step.net().deviceGradients().read(sums.data(), params * sizeof(float));
    world.sumInRankOrder(sums);
    step.net().deviceGradients().write(sums.data(), params * sizeof(float));
    step.applyGradients(1e-4f);
    ctx.finish();
  };
  oneStep();  // warm-up: program builds
  world.barrier();
  const auto t0 = std::chrono::steady_clock::now();
  oneStep();
  const double first = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::vector<float> agreed{world.root() ? static_cast<float>(std::max(3.0, o.seconds / first)) : 0.0f};
  world.sumInRankOrder(agreed);
  const int steps = static_cast<int>(agreed[0]);
  world.barrier();
  const auto t1 = std::chrono::steady_clock::now();
  for (int i = 0; i < steps; ++i) oneStep();
  world.barrier();
  const double perStep = std::chrono::duration<double>(std::chrono::steady_clock::now() - t1).count() / steps;

  if (world.root()) {
    nlohmann::json j{{"benchmark", "data-parallel"},
                     {"ranks", world.size()},
                     {"device", deviceJson(choice.device)},
                     {"device_compute_units_per_rank", choice.device.computeUnits},
                     {"config", o.config.toJson()},
                     {"parameters", o.config.parameterCount()},
                     {"summed_floats", sums.size()},
                     {"global_batch", o.batch},
                     {"batch_per_rank", local},
                     {"sum_in_rank_order_ms_median", rankOrder.median * 1e3},
                     {"mpi_allreduce_ms_median", allreduce.median * 1e3},
                     {"barrier_ms_median", barrier.median * 1e3},
                     {"sum_in_rank_order_ms_min", rankOrder.min * 1e3},
                     {"sum_reps", rankOrder.reps},
                     {"steps", steps},
                     {"step_ms", perStep * 1e3},
                     {"samples_per_s", o.batch / perStep}};
    printResult(j);
  }
  return 0;
}

void addOptions(CLI::App& sub, DataParallelOptions& o) {
  cli::addDeviceOption(sub, o.device);
  sub.add_option("--batch", o.batch, "global batch size (divisible by the ranks)")->check(CLI::PositiveNumber);
  sub.add_option("--seconds", o.seconds, "about how long the timed steps run");
  sub.add_option("--sum-reps", o.sumReps, "repetitions of each sum timed")->check(CLI::PositiveNumber);
  sub.add_option("--w", o.config.w, "observation-map size");
  sub.add_option("--f", o.config.f, "base channel count");
}

}  // namespace

CLPS_BENCH_COMMAND(data_parallel,
                   commandOf<DataParallelOptions>(
                       "data-parallel",
                       "under mpirun: gradient-sum time per step and samples/s of data-parallel training steps",
                       addOptions, runDataParallel));

}  // namespace clps::bench
