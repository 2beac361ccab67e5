// clps-train: trains the network on data rendered on the fly (src/render), or cut from objects on
// disk with --data, on the chosen OpenCL device. Checkpoints every few minutes and on
// SIGINT/SIGTERM/SIGUSR1; --resume continues exactly. Under mpirun (a build with MPI), the
// processes train one model together: docs/training.md, "Several devices and nodes".
#include <csignal>
#include <cstdlib>
#include <functional>
#include <iostream>
#include <memory>

#include "train_options.hpp"
#ifdef CLPS_HAVE_MPI
#include "clps/train/mpi_world.hpp"
#endif

namespace {
std::atomic<bool> gStop{false};
extern "C" void onSignal(int) {
  gStop.store(true);
}
}  // namespace

int main(int argc, char** argv) {
  // Under mpirun this process is one rank of a data-parallel run (MPI_Init before the options:
  // it may take its own out of argv; the core share before the first OpenCL call).
  clps::train::Communicator* ranks = nullptr;  // the MPI world under mpirun
  int localRank = 0, localRanks = 1;            // this process's place on its node
#ifdef CLPS_HAVE_MPI
  std::unique_ptr<clps::train::MpiWorld> world;
  if (clps::train::MpiWorld::launched()) {
    world = std::make_unique<clps::train::MpiWorld>(&argc, &argv);
    world->shareCpuCores();
    ranks = world.get();
    localRank = world->localRank();
    localRanks = world->localSize();
  }
#else
  const char* worldSize = std::getenv("OMPI_COMM_WORLD_SIZE");
  if (worldSize && std::string(worldSize) != "1") {
    std::cerr << "clps-train: error: started by mpirun with " << worldSize
              << " processes, but this clps-train was built without MPI (install Open MPI, scripts/bootstrap.sh, "
                 "and rebuild); each process would train alone\n";
    return clps::cli::kExitBadInput;
  }
#endif
  CLI::App app{"clps-train: train the 4D U-Net heat-map model on rendered data (or objects on disk)", "clps-train"};
  clps::cli::TrainTool tool;
  tool.add(app);
  // Under mpirun a rank whose options do not parse ends every rank: the others would wait for it
  // for ever in their first collective.
  std::function<void(const std::string&)> onUsageError;
#ifdef CLPS_HAVE_MPI
  if (world && world->size() > 1) onUsageError = [&](const std::string& message) { world->abortAll(message, clps::cli::kExitBadInput); };
#endif
  return clps::cli::run(app, argc, argv, [&] {
    if (!tool.evaluate.empty()) return tool.evaluateModel();
    // Every rank checks its options and opens its device before any rank writes to --out; a
    // failure on any of them stops them all here, together (not one waiting for another).
    clps::train::SingleProcess alone;
    clps::train::Communicator& comm = ranks ? *ranks : alone;
    std::unique_ptr<clps::cl::Context> ctx;
    std::unique_ptr<clps::train::Trainer> trainer;
    std::exception_ptr setupError;
    bool clearOut = false;
    try {
      clearOut = tool.prepare(comm.root());
      const auto choice = comm.size() > 1 ? clps::cl::selectDeviceForRank(tool.device, localRank, localRanks)
                                          : clps::cl::selectDevice(tool.device);
      // One write per line: the ranks share the terminal.
      std::cerr << (comm.size() > 1 ? "rank " + std::to_string(comm.rank()) + " of " + std::to_string(comm.size()) + ": " : "") +
                       "device: [" + std::to_string(choice.device.index) + "] " + choice.device.label() + " (" + choice.reason +
                       "), " + std::to_string(choice.device.computeUnits) + " compute units\n";
      ctx = std::make_unique<clps::cl::Context>(choice.device);
      tool.o.communicator = &comm;
      trainer = std::make_unique<clps::train::Trainer>(*ctx, tool.o);
      const auto& o = trainer->options();  // with a resume's settings
      if (comm.root())
        std::cerr << "model: " << o.model.describe() << ", " << o.model.parameterCount() << " parameters; batch " << o.batch
                  << (comm.size() > 1 ? " (" + std::to_string(o.batch / std::max(1, comm.size())) + " per rank)" : "")
                  << "; output " << tool.out << "\n"
                  << "learning rate: " << o.schedule.base << " x " << o.schedule.decay << " per " << o.schedule.everySamples
                  << " samples" << (o.schedule.decayFromSamples ? " after " + std::to_string(o.schedule.decayFromSamples) : "")
                  << "; now " << o.schedule.at(trainer->startSamples()) << "\n";
    } catch (...) {
      setupError = std::current_exception();
    }
    if (comm.orAll(setupError ? 1u : 0u)) {
      if (setupError) std::rethrow_exception(setupError);
      throw clps::train::StoppedTogether("rank " + std::to_string(comm.rank()) +
                                         ": stopped: another rank could not start (its message says why)");
    }
    std::signal(SIGINT, onSignal);
    std::signal(SIGTERM, onSignal);
    std::signal(SIGUSR1, onSignal);  // what mpirun forwards to every rank (it ends them on SIGINT/SIGTERM)
    clps::train::TrainerResult r;
    try {
      // --overwrite: the earlier run's files go once every rank has started, so that a run that
      // cannot start leaves them; none of them (curves.png, snapshots/) stays beside the new run's.
      if (clearOut && comm.root()) tool.removeEarlierRun();
      r = trainer->run(&gStop);
    } catch (const clps::train::StoppedTogether&) {
      throw;
    } catch (const std::exception& e) {
      // One rank's failure outside a step (e.g. rank 0 writing a file): the others cannot learn
      // of it in a collective, so every rank is ended.
#ifdef CLPS_HAVE_MPI
      if (world && world->size() > 1) world->abortAll(e.what(), clps::cli::kExitBadInput);
#endif
      throw;
    }
    if (!r.validation.empty() && comm.root())
      std::cout << "validation mean angular error: " << r.validation.front().meanAngularError << " deg at step "
                << r.validation.front().step << " -> " << r.validation.back().meanAngularError << " deg at step "
                << r.validation.back().step << "\n";
    return 0;
  }, onUsageError);
}
