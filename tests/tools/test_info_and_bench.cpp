// clps-info and clps-bench as a user runs them, including their error paths.
// CLPS_TEST_LABEL_DEVICE
#include <gtest/gtest.h>

#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "support/run_tool.hpp"

using clps::testing::runTool;

TEST(ClpsInfo, ListsDevicesAndMarksTheChosenOne) {
  auto r = runTool("clps-info", "");
  ASSERT_EQ(r.exitCode, 0) << r.output;
  EXPECT_NE(r.output.find("Chosen: ["), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("compute units"), std::string::npos) << r.output;
  auto j = runTool("clps-info", "--json");
  ASSERT_EQ(j.exitCode, 0) << j.output;
  auto parsed = nlohmann::json::parse(j.out);
  EXPECT_GE(parsed["devices"].size(), 1u);
}

TEST(ClpsInfo, SelectorMatchingNothingFailsAndListsDevices) {
  auto r = runTool("clps-info", "--device no-such-device-xyz");
  EXPECT_NE(r.exitCode, 0);
  EXPECT_NE(r.output.find("no-such-device-xyz"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("found:"), std::string::npos) << r.output;
  auto env = runTool("clps-info", "", "CLPS_DEVICE=no-such-device-xyz ");
  EXPECT_NE(env.exitCode, 0);
  EXPECT_NE(env.output.find("CLPS_DEVICE=no-such-device-xyz"), std::string::npos) << env.output;
}

TEST(ClpsInfo, NoPlatformSaysHowToInstallPocl) {
  // An empty vendor folder makes the ICD loader find no platform at all.
  const auto empty = std::filesystem::temp_directory_path() / ("clps-no-icd-" + std::to_string(getpid()));
  std::filesystem::create_directories(empty);
  auto r = runTool("clps-info", "", "OCL_ICD_VENDORS='" + empty.string() + "' OPENCL_VENDOR_PATH='" + empty.string() + "' ");
  std::filesystem::remove_all(empty);
  EXPECT_EQ(r.exitCode, 2) << r.output;
  EXPECT_NE(r.output.find("pocl-opencl-icd"), std::string::npos) << r.output;
}

// An unwritable POCL_CACHE_DIR made PoCL fail to start, reported as "no OpenCL
// platform found ... install PoCL" although PoCL is installed.
TEST(ClpsInfo, UnwritablePoclCacheDirIsNamed) {
  auto r = runTool("clps-info", "", "POCL_CACHE_DIR=/proc/clps-no-such-cache ");
  if (r.exitCode == 0) GTEST_SKIP() << "this OpenCL platform starts without a PoCL cache: " << r.output;
  EXPECT_EQ(r.exitCode, 2) << r.output;
  EXPECT_NE(r.output.find("POCL_CACHE_DIR=/proc/clps-no-such-cache cannot be created"), std::string::npos) << r.output;
  EXPECT_EQ(r.output.find("pocl-opencl-icd"), std::string::npos) << "not the install hint: " << r.output;
}

TEST(ClpsInfo, UnknownOptionPrintsUsage) {
  auto r = runTool("clps-info", "--no-such-option");
  EXPECT_NE(r.exitCode, 0);
  EXPECT_NE(r.output.find("Usage"), std::string::npos) << r.output;
}

TEST(ClpsBench, PeakPrintsJsonWithBothRates) {
  auto r = runTool("clps-bench", "peak --seconds 0.2");
  ASSERT_EQ(r.exitCode, 0) << r.output;
  auto j = nlohmann::json::parse(r.out);
  EXPECT_GT(j["device_fma_gflops"].get<double>(), 0);
  EXPECT_GT(j["host_fma_gflops"].get<double>(), 0);
  EXPECT_GT(j["device_triad_gbs"].get<double>(), 0);
  EXPECT_TRUE(j.contains("device_over_host_fma"));
}

namespace {
// Every record of the convolution benchmarks carries the passed check of its pass against the
// op's reference, made before the timing.
void expectEveryRecordChecked(const nlohmann::json& records, size_t expected) {
  EXPECT_EQ(records.size(), expected);
  for (const auto& r : records) {
    ASSERT_TRUE(r.contains("reference_check")) << r.dump();
    EXPECT_TRUE(r["reference_check"]["passed"].get<bool>()) << r.dump();
    EXPECT_EQ(r["reference_check"]["n"].get<int>(), 1) << r.dump();
  }
}
}  // namespace

TEST(ClpsBench, Conv2dChecksEachPassAgainstItsReferenceBeforeTiming) {
  auto r = runTool("clps-bench", "conv2d --batch 2 --seconds 0.01 --no-cpu-time --filter final");
  ASSERT_EQ(r.exitCode, 0) << r.output;
  const auto j = nlohmann::json::parse(r.out);
  expectEveryRecordChecked(j["records"], 3);  // final_1x1: forward, backward_data, backward_weights
  EXPECT_EQ(j["records"][0]["shape"]["layer"], "final_1x1");
}

TEST(ClpsBench, Conv4dTimesTheModelsLayersAfterCheckingThem) {
  auto r = runTool("clps-bench", "conv4d --batch 1 --tile 7 --seconds 0.01 --peak-seconds 0.05 --only conv2_obs");
  ASSERT_EQ(r.exitCode, 0) << r.output;
  const auto j = nlohmann::json::parse(r.out);
  expectEveryRecordChecked(j["records"], 4);
  std::vector<std::string> names;
  for (const auto& k : j["records"]) names.push_back(k["name"]);
  EXPECT_EQ(names, (std::vector<std::string>{"n1.conv2_obs.forward", "n1.conv2_obs.backward_data",
                                             "n1.conv2_obs.backward_weights", "tile.conv2_obs.forward"}));
  // The tile's forward is checked at its shape (5 x 5 after the first pair) on its first output row.
  const auto& tile = j["records"][3];
  EXPECT_EQ(tile["shape"]["bh"], 5);
  // One output row of the 5 (a photometric convolution keeps the rows).
  EXPECT_EQ(tile["reference_check"]["output_elements"].get<size_t>(), 5 * tile["reference_check"]["elements"].get<size_t>());
}

TEST(ClpsBench, NeedsASubcommand) {
  auto r = runTool("clps-bench", "");
  EXPECT_NE(r.exitCode, 0);
}
