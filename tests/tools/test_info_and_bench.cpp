// clps-info and clps-bench as a user runs them, including their error paths.
// CLPS_TEST_LABEL_DEVICE
#include <gtest/gtest.h>

#include <filesystem>
#include <nlohmann/json.hpp>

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

// Issue 17, item 15: an unwritable POCL_CACHE_DIR made PoCL fail to start, reported as "no OpenCL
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

TEST(ClpsBench, NeedsASubcommand) {
  auto r = runTool("clps-bench", "");
  EXPECT_NE(r.exitCode, 0);
}
