#include "clps/train/mpi_world.hpp"

#include <mpi.h>

#include <cstdlib>
#include <iostream>
#include <thread>

#include "clps/runtime/error.hpp"

namespace clps::train {
namespace {
void check(int rc, const char* what) {
  if (rc != MPI_SUCCESS) {
    char text[MPI_MAX_ERROR_STRING];
    int len = 0;
    MPI_Error_string(rc, text, &len);
    throw clps::Error(std::string("MPI: ") + what + " failed: " + std::string(text, static_cast<size_t>(len)));
  }
}
}  // namespace

MpiWorld::MpiWorld(int* argc, char*** argv) {
  int provided = 0;
  check(MPI_Init_thread(argc, argv, MPI_THREAD_FUNNELED, &provided), "MPI_Init_thread");
  MPI_Comm_rank(MPI_COMM_WORLD, &rank_);
  MPI_Comm_size(MPI_COMM_WORLD, &size_);
  MPI_Comm node;
  check(MPI_Comm_split_type(MPI_COMM_WORLD, MPI_COMM_TYPE_SHARED, rank_, MPI_INFO_NULL, &node), "MPI_Comm_split_type");
  MPI_Comm_rank(node, &localRank_);
  MPI_Comm_size(node, &localSize_);
  MPI_Comm_free(&node);
}

MpiWorld::~MpiWorld() { MPI_Finalize(); }

// Every rank receives every rank's vector and adds them up in rank order itself: MPI_Allreduce
// leaves the order (and so the rounding, and whether all ranks get the same bytes) to the
// library. The traffic is N vectors per rank instead of about 2: for a few GPUs or nodes and a
// 2 MiB gradient it is small beside a training step (docs/training.md has the measurement).
void MpiWorld::sumInRankOrder(std::vector<float>& values) {
  if (size_ == 1) return;
  const size_t n = values.size();
  gathered_.resize(n * static_cast<size_t>(size_));
  check(MPI_Allgather(values.data(), static_cast<int>(n), MPI_FLOAT, gathered_.data(), static_cast<int>(n), MPI_FLOAT,
                      MPI_COMM_WORLD),
        "MPI_Allgather of the gradients");
  for (size_t i = 0; i < n; ++i) values[i] = gathered_[i];
  for (int r = 1; r < size_; ++r) {
    const float* g = gathered_.data() + n * static_cast<size_t>(r);
    for (size_t i = 0; i < n; ++i) values[i] += g[i];
  }
}

unsigned MpiWorld::orAll(unsigned bits) {
  unsigned out = 0;
  check(MPI_Allreduce(&bits, &out, 1, MPI_UNSIGNED, MPI_BOR, MPI_COMM_WORLD), "MPI_Allreduce of the stop flags");
  return out;
}

bool MpiWorld::sameOnAll(uint64_t value) {
  uint64_t lo = 0, hi = 0;
  check(MPI_Allreduce(&value, &lo, 1, MPI_UINT64_T, MPI_MIN, MPI_COMM_WORLD), "MPI_Allreduce (min)");
  check(MPI_Allreduce(&value, &hi, 1, MPI_UINT64_T, MPI_MAX, MPI_COMM_WORLD), "MPI_Allreduce (max)");
  return lo == hi;
}

void MpiWorld::allreduceSum(std::vector<float>& values) {
  check(MPI_Allreduce(MPI_IN_PLACE, values.data(), static_cast<int>(values.size()), MPI_FLOAT, MPI_SUM, MPI_COMM_WORLD),
        "MPI_Allreduce");
}

void MpiWorld::barrier() { check(MPI_Barrier(MPI_COMM_WORLD), "MPI_Barrier"); }

void MpiWorld::abortAll(const std::string& message, int code) {
  std::cerr << "clps-train rank " << rank_ << " of " << size_ << ": " << message << "; stopping every rank" << std::endl;
  MPI_Abort(MPI_COMM_WORLD, code);
  std::_Exit(code);  // MPI_Abort does not return; this keeps [[noreturn]] true if it did
}

bool MpiWorld::launched() {
  for (const char* v : {"OMPI_COMM_WORLD_SIZE", "PMIX_RANK", "PMI_SIZE"})
    if (std::getenv(v)) return true;
  return false;
}

void MpiWorld::shareCpuCores() const {
  if (std::getenv("POCL_MAX_PTHREAD_COUNT")) return;
  const int cores = static_cast<int>(std::thread::hardware_concurrency());
  const int share = std::max(1, cores / std::max(1, localSize_));
  setenv("POCL_MAX_PTHREAD_COUNT", std::to_string(share).c_str(), 1);
}

}  // namespace clps::train
