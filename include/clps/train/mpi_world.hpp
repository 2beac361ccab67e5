// The Communicator of `mpirun -np N`: MPI_COMM_WORLD (Open MPI). Only in builds where CMake found
// MPI (the clps_mpi library; CLPS_HAVE_MPI is then defined for its users).
#pragma once

#include <string>
#include <vector>

#include "clps/train/communicator.hpp"

namespace clps::train {

class MpiWorld final : public Communicator {
 public:
  // MPI_Init (with thread support "funneled": the renderer's threads never call MPI).
  MpiWorld(int* argc, char*** argv);
  ~MpiWorld() override;  // MPI_Finalize
  MpiWorld(const MpiWorld&) = delete;
  MpiWorld& operator=(const MpiWorld&) = delete;

  int rank() const override { return rank_; }
  int size() const override { return size_; }
  // The ranks on this node and this rank's place among them (device choice, core share).
  int localRank() const { return localRank_; }
  int localSize() const { return localSize_; }
  void sumInRankOrder(std::vector<float>& values) override;
  unsigned orAll(unsigned bits) override;
  bool sameOnAll(uint64_t value) override;
  // MPI_Allreduce(MPI_SUM) of the same values, for clps-bench's comparison only (its order of
  // summation is the library's).
  void allreduceSum(std::vector<float>& values);
  void barrier();
  // Prints "clps-train rank r: message" and ends every rank (MPI_Abort): for a failure the other
  // ranks cannot learn of in a collective (they would wait for this rank for ever).
  [[noreturn]] void abortAll(const std::string& message, int code);

  // True when this process was started by mpirun (Open MPI's or a PMI launcher's environment).
  static bool launched();
  // On a CPU, each rank's PoCL device gets its share of the node's cores: sets
  // POCL_MAX_PTHREAD_COUNT (PoCL's pthread device threads, and its compute-unit count) to
  // max(1, cores / ranks on the node) unless the user set it. Before the first OpenCL call.
  void shareCpuCores() const;

 private:
  int rank_ = 0, size_ = 1, localRank_ = 0, localSize_ = 1;
  std::vector<float> gathered_;
};

}  // namespace clps::train
