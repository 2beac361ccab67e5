// The device table (include/clps/runtime/kernel_params.hpp): one row per device class, the GPU
// rows the same parameters (so that the one forced GPU pass of CI covers them all), overrides
// checked by name and range, a forced class that lowers the device's limits, and the limits
// checked before every launch and allocation with the kernel or the limit named.
// CLPS_TEST_LABEL_DEVICE
#include <cstdlib>
#include <string>
#include <vector>

#include "clps/runtime/context.hpp"
#include "clps/runtime/error.hpp"
#include "clps/runtime/kernel_params.hpp"
#include "support/errors.hpp"
#include "support/harness.hpp"

using namespace clps;
using clps::testing::expectErrorContaining;
using clps::testing::testContext;

namespace {

// An environment variable set for one scope.
struct ScopedEnv {
  ScopedEnv(const char* name, const char* value) : name_(name) {
    if (const char* old = std::getenv(name)) old_ = old, had_ = true;
    setenv(name, value, 1);
  }
  ~ScopedEnv() { had_ ? setenv(name_, old_.c_str(), 1) : unsetenv(name_); }
  const char* name_;
  std::string old_;
  bool had_ = false;
};

// The real device, as listed (not as this process's context may force it).
cl::DeviceInfo realDevice() {
  for (const auto& d : cl::listDevices())
    if (d.id == testContext().deviceId()) return d;
  return testContext().device();
}

}  // namespace

TEST(DeviceTable, OneRowPerClassInEnumOrder) {
  const auto& table = cl::deviceTable();
  const cl::DeviceClass all[] = {cl::DeviceClass::Cpu,      cl::DeviceClass::NvidiaGpu, cl::DeviceClass::AmdGpu,
                                 cl::DeviceClass::IntelGpu, cl::DeviceClass::OtherGpu,  cl::DeviceClass::Other};
  ASSERT_EQ(table.size(), std::size(all));
  for (size_t i = 0; i < table.size(); ++i) {
    EXPECT_EQ(table[i].deviceClass, all[i]);
    EXPECT_EQ(cl::parseDeviceClass(cl::deviceClassName(all[i])), all[i]);
  }
}

// CI forces the "gpu" class once (tests/CMakeLists.txt, label gpu-class): that covers every GPU
// vendor only while their rows agree, and "gpu"'s limits are the strictest of them.
TEST(DeviceTable, GpuRowsShareTheForcedPassParametersAndItsLimitsAreTheStrictest) {
  const auto& forced = cl::deviceTableRow(cl::DeviceClass::OtherGpu);
  for (auto c : {cl::DeviceClass::NvidiaGpu, cl::DeviceClass::AmdGpu, cl::DeviceClass::IntelGpu, cl::DeviceClass::Other}) {
    const auto& row = cl::deviceTableRow(c);
    SCOPED_TRACE(cl::deviceClassName(c));
    EXPECT_EQ(cl::describeParams(row.params), cl::describeParams(forced.params))
        << "a GPU row with its own parameters needs its own forced pass in tests/CMakeLists.txt";
    EXPECT_GE(row.limits.maxWorkGroupSize, forced.limits.maxWorkGroupSize);
    EXPECT_GE(row.limits.localMemBytes, forced.limits.localMemBytes);
  }
  // The CPU and GPU rows differ where the device does: vectors and work-group sizes.
  const auto& cpu = cl::deviceTableRow(cl::DeviceClass::Cpu).params;
  EXPECT_NE(cpu.conv2d.maxVector, forced.params.conv2d.maxVector);
  EXPECT_NE(cpu.photometric.maxVector, forced.params.photometric.maxVector);
  EXPECT_NE(cpu.spatial.maxVector, forced.params.spatial.maxVector);
  EXPECT_NE(cpu.observationMap.local, forced.params.observationMap.local);
}

TEST(DeviceTable, EveryRowsWorkGroupsAndLocalMemoryFitItsLimits) {
  for (const auto& row : cl::deviceTable()) {
    SCOPED_TRACE(cl::deviceClassName(row.deviceClass));
    const auto& p = row.params;
    for (size_t local : {p.conv2d.local, p.observationMap.local, p.elementwise.local, p.elementwise.lossReduceGroup,
                         p.elementwise.decodeLocal, p.conv4d.packLocal, p.spatial.itemsPerGroup})
      EXPECT_LE(local, row.limits.maxWorkGroupSize);
    // The largest 2-D groups: a 48-cell map row's blocks x rows per group.
    EXPECT_LE(size_t(48 / p.photometric.cellsPerItem) * p.photometric.rowsPerGroup, row.limits.maxWorkGroupSize);
    EXPECT_LE(size_t(48 / p.fused.cellsPerItem) * p.fused.firstRowsPerGroup, row.limits.maxWorkGroupSize);
    EXPECT_LE(p.elementwise.lossReduceGroup * sizeof(float), row.limits.localMemBytes);
  }
}

TEST(DeviceTable, CpuRowTakesTheNativeVectorWidth) {
  cl::DeviceInfo d = realDevice();
  d.deviceClass = cl::DeviceClass::Cpu;
  // Entries sized by the register file: AVX2's 16 registers hold fewer 16-lane accumulators.
  struct Row {
    int width, maxVector, gradChannelGroup, wideRowAccumulators, columnsPerItem, step3Accumulators;
  };
  for (const Row& row : {Row{8, 8, 1, 4, 2, 10}, Row{16, 16, 2, 16, 6, 16}}) {
    SCOPED_TRACE("native vector width " + std::to_string(row.width));
    d.nativeVectorWidthFloat = row.width;
    const auto p = cl::kernelParamsFor(d);
    EXPECT_EQ(p.conv2d.maxVector, row.maxVector);
    EXPECT_EQ(p.photometric.gradChannelGroup, row.gradChannelGroup);
    EXPECT_EQ(p.spatial.wideRowAccumulators, row.wideRowAccumulators);
    EXPECT_EQ(p.spatial.columnsPerItem, row.columnsPerItem);
    EXPECT_EQ(p.conv2d.step3Accumulators, row.step3Accumulators);
  }
  d.nativeVectorWidthFloat = 1;  // Oclgrind reports 1: the AVX2 path
  EXPECT_EQ(cl::kernelParamsFor(d).conv2d.maxVector, 8);
  d.deviceClass = cl::DeviceClass::NvidiaGpu;
  EXPECT_EQ(cl::kernelParamsFor(d).conv2d.maxVector, 4);
}

TEST(DeviceTable, OverridesApplyByNameAndAreChecked) {
  cl::DeviceInfo d = realDevice();
  d.deviceClass = cl::DeviceClass::Cpu;
  const auto p = cl::kernelParamsFor(d, "conv2d.local=32  photometric.max_vector=8 spatial.columns_per_item=4");
  EXPECT_EQ(p.conv2d.local, 32u);
  EXPECT_EQ(p.photometric.maxVector, 8);
  EXPECT_EQ(p.spatial.columnsPerItem, 4);
  EXPECT_EQ(p.photometric.cellsPerItem, cl::deviceTableRow(cl::DeviceClass::Cpu).params.photometric.cellsPerItem);
  expectErrorContaining([&] { cl::kernelParamsFor(d, "conv2d.tile=4"); }, {"CLPS_KERNEL_PARAMS", "conv2d.tile"});
  expectErrorContaining([&] { cl::kernelParamsFor(d, "spatial.max_vector=6"); }, {"spatial.max_vector", "0 (native), 4, 8 or 16"});
  expectErrorContaining([&] { cl::kernelParamsFor(d, "conv2d.local=0"); }, {"conv2d.local", "1..4096"});
  expectErrorContaining([&] { cl::kernelParamsFor(d, "elementwise.loss_reduce_group=48"); }, {"power of two"});
  expectErrorContaining([&] { cl::kernelParamsFor(d, "conv2d.local=3x"); }, {"conv2d.local", "not an integer"});
  expectErrorContaining([&] { cl::kernelParamsFor(d, "conv2d.local"); }, {"family.name=value"});
}

TEST(DeviceTable, ForcedClassReplacesTheClassAndLowersTheLimits) {
  const cl::DeviceInfo real = realDevice();
  const cl::DeviceInfo same = cl::applyForcedClass(real, "");
  EXPECT_FALSE(same.classForced);
  EXPECT_EQ(same.maxWorkGroupSize, real.maxWorkGroupSize);
  const cl::DeviceInfo nvidia = cl::applyForcedClass(real, "nvidia-gpu");
  EXPECT_TRUE(nvidia.classForced);
  EXPECT_EQ(nvidia.deviceClass, cl::DeviceClass::NvidiaGpu);
  EXPECT_LE(nvidia.maxWorkGroupSize, 1024u);
  EXPECT_LE(nvidia.localMemBytes, 48u * 1024);
  for (size_t s : nvidia.maxWorkItemSizes) EXPECT_LE(s, 1024u);
  expectErrorContaining([&] { cl::applyForcedClass(real, "tpu"); }, {"tpu", "CLPS_DEVICE_CLASS", "nvidia-gpu"});
}

TEST(DeviceTable, ContextTakesTheForcedClassAndOverridesFromTheEnvironment) {
  ScopedEnv cls("CLPS_DEVICE_CLASS", "gpu");
  ScopedEnv over("CLPS_KERNEL_PARAMS", "elementwise.local=32");
  cl::Context ctx(realDevice());
  EXPECT_EQ(ctx.device().deviceClass, cl::DeviceClass::OtherGpu);
  EXPECT_EQ(ctx.params().conv2d.maxVector, 4);
  EXPECT_EQ(ctx.params().elementwise.local, 32u);
  EXPECT_LE(ctx.device().maxWorkGroupSize, 256u);
}

TEST(DeviceLimits, BufferBeyondTheLargestAllocationNamesTheLimit) {
  cl::DeviceInfo d = testContext().device();
  d.maxAllocBytes = 1 << 20;
  cl::Context ctx(d);
  EXPECT_NO_THROW(cl::Buffer(ctx, 1 << 20));
  expectErrorContaining([&] { cl::Buffer(ctx, (1 << 20) + 4); }, {"1048580 bytes", "CL_DEVICE_MAX_MEM_ALLOC_SIZE", "1 MiB"});
}

TEST(DeviceLimits, LaunchBeyondTheLocalMemoryNamesTheKernelAndTheLimit) {
  cl::DeviceInfo d = testContext().device();
  cl::Context roomy(d);
  cl::Kernel fits = roomy.kernel("heatmap_loss", "heatmap_mse_reduce", "-DLOSS_WG=64");
  const size_t used = fits.localMemBytes(roomy.deviceId());
  ASSERT_GE(used, 64 * sizeof(float)) << "the loss reduction's __local array is not reported";
  d.localMemBytes = used - 4;
  cl::Context tight(d);
  cl::Kernel reduce = tight.kernel("heatmap_loss", "heatmap_mse_reduce", "-DLOSS_WG=64");
  expectErrorContaining([&] { cl::launch(tight, reduce, 64, 64); },
                        {"heatmap_mse_reduce", std::to_string(used) + " bytes of local memory", "CL_DEVICE_LOCAL_MEM_SIZE"});
}

TEST(DeviceLimits, LaunchBeyondTheWorkGroupLimitNamesTheKernelAndTheLimit) {
  cl::DeviceInfo d = testContext().device();
  d.maxWorkGroupSize = 16;
  cl::Context ctx(d);
  cl::Kernel k = ctx.kernel("activation", "relu_backward");
  expectErrorContaining([&] { cl::launch(ctx, k, 64, 32); }, {"relu_backward", "outside 1..16", "CL_DEVICE_MAX_WORK_GROUP_SIZE"});
}
