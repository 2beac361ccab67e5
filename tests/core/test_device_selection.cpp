// Device selection precedence and its error messages, on synthetic device lists (no OpenCL calls).
#include <gtest/gtest.h>

#include "clps/runtime/device.hpp"
#include "clps/runtime/error.hpp"

using namespace clps::cl;

namespace {
std::vector<DeviceInfo> fakeDevices() {
  std::vector<DeviceInfo> v(3);
  v[0].index = 0, v[0].platformName = "Portable Computing Language", v[0].name = "pthread-skylake", v[0].type = CL_DEVICE_TYPE_CPU;
  v[1].index = 1, v[1].platformName = "NVIDIA CUDA", v[1].name = "NVIDIA H100", v[1].type = CL_DEVICE_TYPE_GPU;
  v[2].index = 2, v[2].platformName = "Other", v[2].name = "Accel", v[2].type = CL_DEVICE_TYPE_ACCELERATOR;
  return v;
}
}  // namespace

TEST(DeviceSelection, DefaultIsTheFirstGpu) {
  auto c = selectDevice(fakeDevices(), "", "");
  EXPECT_EQ(c.device.index, 1);
  EXPECT_NE(c.reason.find("default"), std::string::npos);
}

TEST(DeviceSelection, DefaultWithoutGpuIsTheFirstDevice) {
  auto v = fakeDevices();
  v.erase(v.begin() + 1);
  EXPECT_EQ(selectDevice(v, "", "").device.index, 0);
}

TEST(DeviceSelection, CommandLineBeatsEnvironmentBeatsDefault) {
  EXPECT_EQ(selectDevice(fakeDevices(), "", "pthread").device.index, 0);
  EXPECT_EQ(selectDevice(fakeDevices(), "2", "pthread").device.index, 2);
  EXPECT_EQ(selectDevice(fakeDevices(), "", "2").device.index, 2);
}

TEST(DeviceSelection, SubstringMatchesPlatformOrDeviceCaseInsensitively) {
  EXPECT_EQ(selectDevice(fakeDevices(), "h100", "").device.index, 1);
  EXPECT_EQ(selectDevice(fakeDevices(), "portable", "").device.index, 0);
}

TEST(DeviceSelection, NoMatchNamesTheSelectorAndListsTheDevices) {
  try {
    selectDevice(fakeDevices(), "radeon", "");
    FAIL();
  } catch (const DeviceError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("--device radeon"), std::string::npos) << msg;
    EXPECT_NE(msg.find("NVIDIA H100"), std::string::npos) << msg;
    EXPECT_NE(msg.find("pthread-skylake"), std::string::npos) << msg;
  }
  EXPECT_THROW(selectDevice(fakeDevices(), "7", ""), DeviceError);       // index out of range
  EXPECT_THROW(selectDevice(fakeDevices(), "", "nothing"), DeviceError);  // from the environment
}

// Data-parallel training: each rank on a node its own device.
TEST(DeviceSelection, RanksTakeTheNodesGpusInTurnOrTheirItemOfAList) {
  auto v = fakeDevices();
  v.push_back(v[1]);
  v[3].index = 3, v[3].name = "NVIDIA H100 (2)";
  EXPECT_EQ(selectDeviceForRank(v, "", "", 0, 2).device.index, 1);
  EXPECT_EQ(selectDeviceForRank(v, "", "", 1, 2).device.index, 3);
  EXPECT_EQ(selectDeviceForRank(v, "", "", 2, 3).device.index, 1);  // more ranks than GPUs: in turn
  std::vector<DeviceInfo> cpuOnly{fakeDevices()[0]};
  EXPECT_EQ(selectDeviceForRank(cpuOnly, "", "", 1, 2).device.index, 0);  // one CPU device, shared
  EXPECT_EQ(selectDeviceForRank(v, "2,0", "", 0, 2).device.index, 2);
  EXPECT_EQ(selectDeviceForRank(v, "2,0", "", 1, 2).device.index, 0);
  EXPECT_EQ(selectDeviceForRank(v, "", "0,h100 (2)", 1, 2).device.index, 3);
  EXPECT_EQ(selectDeviceForRank(v, "pthread", "", 1, 2).device.index, 0);  // one selector: every rank's
  try {
    selectDeviceForRank(v, "0,1", "", 0, 3);
    FAIL();
  } catch (const DeviceError& e) {
    EXPECT_NE(std::string(e.what()).find("--device 0,1 lists 2 devices for the 3 ranks"), std::string::npos) << e.what();
  }
}
