// clps-train under mpirun as a user runs it (a build with MPI; skipped otherwise): two ranks, one
// core each, train and write one output folder; a one-process clps-train resumes their
// checkpoint; a batch the ranks do not divide, or one rank's options that do not parse, is exit 2
// before anything is written.
// CLPS_TEST_LABEL_DEVICE
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <thread>

#include "support/files.hpp"
#include "support/run_tool.hpp"

using clps::testing::runCommand;
using clps::testing::runTool;
using clps::testing::toolPath;
namespace fs = std::filesystem;

namespace {
#ifdef CLPS_MPIEXEC
std::string mpirun2(const std::string& args) {
  return std::string(CLPS_MPIEXEC) + " --allow-run-as-root --oversubscribe -np 2 " + toolPath("clps-train") + " " + args;
}
#endif
const std::string kSmall = " --batch 4 --w 16 --f 4 --validation-samples 8 --validate-every 0 --log-every 1";
}  // namespace

TEST(ClpsTrainMpi, TwoRanksTrainOneFolderThatOneProcessResumes) {
#ifndef CLPS_MPIEXEC
  GTEST_SKIP() << "built without MPI";
#else
  const fs::path out = clps::testing::freshTempDir("train-mpi", false);
  auto r = runCommand(mpirun2("-o " + out.string() + " --steps 2" + kSmall));
  ASSERT_EQ(r.exitCode, 0) << r.output;
  // Each rank its device; on PoCL with its share of the cores (here 2 cores: 1 compute unit each).
  for (const char* rank : {"rank 0 of 2: device: ", "rank 1 of 2: device: "}) {
    const auto at = r.output.find(rank);
    ASSERT_NE(at, std::string::npos) << r.output;
    const std::string line = r.output.substr(at, r.output.find('\n', at) - at);
    if (!std::getenv("POCL_MAX_PTHREAD_COUNT") && line.find("Portable Computing Language") != std::string::npos) {
      const std::string share = std::to_string(std::max(1u, std::thread::hardware_concurrency() / 2));
      EXPECT_NE(line.find(", " + share + " compute units"), std::string::npos) << line;
    }
  }
  for (const char* f : {"checkpoint.safetensors", "model.safetensors", "log.csv"}) EXPECT_TRUE(fs::exists(out / f)) << f;
  auto resumed = runTool("clps-train", "--resume " + (out / "checkpoint.safetensors").string() + " -o " + out.string() +
                                           " --steps 3 --validate-every 0 --log-every 1 --validation-samples 8");
  ASSERT_EQ(resumed.exitCode, 0) << resumed.output;
  EXPECT_NE(resumed.output.find("finished at step 3 (12 samples"), std::string::npos) << resumed.output;
#endif
}

TEST(ClpsTrainMpi, ABatchTheRanksDoNotDivideIsExitTwoAndWritesNothing) {
#ifndef CLPS_MPIEXEC
  GTEST_SKIP() << "built without MPI";
#else
  const fs::path out = clps::testing::freshTempDir("train-mpi-batch", false);  // removed, not created
  auto r = runCommand(mpirun2("-o " + out.string() + " --steps 2 --batch 3 --w 16 --f 4"));
  EXPECT_EQ(r.exitCode, 2) << r.output;
  EXPECT_NE(r.output.find("--batch 3 is not divisible by the 2 ranks"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(out));
#endif
}

// One rank whose options do not parse (its --init names a missing file; mpirun's MPMD form gives
// each rank its own) ends the whole job quickly, exit 2 with that rank's message: the other rank
// waited for it for ever in its first collective. `timeout`: the hang it was.
TEST(ClpsTrainMpi, ARankWhoseOptionsDoNotParseEndsEveryRank) {
#ifndef CLPS_MPIEXEC
  GTEST_SKIP() << "built without MPI";
#else
  const fs::path out = clps::testing::freshTempDir("train-mpi-parse", false);  // removed, not created
  const std::string tool = toolPath("clps-train"), args = " -o " + out.string() + " --steps 2" + kSmall;
  const auto r = runCommand("timeout 120 " + std::string(CLPS_MPIEXEC) + " --allow-run-as-root --oversubscribe -np 1 " + tool +
                            args + " : -np 1 " + tool + args + " --init " + (out.parent_path() / "no-such-model").string());
  EXPECT_EQ(r.exitCode, 2) << r.output;
  EXPECT_NE(r.output.find("--init"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("no-such-model"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(out / "checkpoint.safetensors"));
#endif
}
