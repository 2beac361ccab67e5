// The processes that train one model together (data parallelism): what the Trainer asks of them
// at the gradient sum, the stop decision and the consistency check of checkpoints. A run of one
// process uses SingleProcess; `mpirun -np N clps-train` an MpiWorld (include/clps/train/mpi_world.hpp,
// built when CMake finds MPI). Every call is collective: every rank makes it, in the same order.
#pragma once

#include <cstdint>
#include <vector>

#include "clps/runtime/error.hpp"

namespace clps::train {

class Communicator {
 public:
  virtual ~Communicator() = default;
  virtual int rank() const = 0;
  virtual int size() const = 0;
  bool root() const { return rank() == 0; }
  // values <- the sum over ranks of values, as ((v_0 + v_1) + v_2) + ... in rank order: the same
  // bytes on every rank, whatever the timing or the MPI library's collective algorithm.
  virtual void sumInRankOrder(std::vector<float>& values) = 0;
  // The bitwise OR of every rank's bits.
  virtual unsigned orAll(unsigned bits) = 0;
  // True when every rank passed the same value.
  virtual bool sameOnAll(uint64_t value) = 0;
};

// An error every rank raised at the same point of the run, after a collective told them all
// (a rank's failure in a step, divergence, ranks whose weights differ): the processes end
// normally with it; any other error on one rank ends every rank with MpiWorld::abortAll.
class StoppedTogether : public clps::Error {
 public:
  using clps::Error::Error;
};

class SingleProcess final : public Communicator {
 public:
  int rank() const override { return 0; }
  int size() const override { return 1; }
  void sumInRankOrder(std::vector<float>&) override {}
  unsigned orAll(unsigned bits) override { return bits; }
  bool sameOnAll(uint64_t) override { return true; }
};

}  // namespace clps::train
