// The OpenCL runtime layer on the real device (PoCL in CI): every kernel file builds, programs
// are cached, build failures carry their log, launches round global sizes and check limits.
// CLPS_TEST_LABEL_DEVICE
#include <cstdlib>
#include <filesystem>
#include <fstream>

#include "clps/runtime/kernel_sources.hpp"
#include "support/harness.hpp"

using namespace clps;
using clps::testing::testContext;

// OpenCL compiles at run time: a green host build proves nothing about the .cl files.
TEST(Runtime, EveryKernelFileBuildsOnTheCurrentDevice) {
  auto families = cl::kernelFamilies();
  ASSERT_FALSE(families.empty());
  for (const auto& f : families) {
    SCOPED_TRACE("kernels/" + f + ".cl");
    EXPECT_NO_THROW(testContext().program(f)) << f;
  }
}

TEST(Runtime, ProgramsAreCachedPerSourceAndOptions) {
  auto& ctx = testContext();
  cl_program a = ctx.program("peak");
  EXPECT_EQ(a, ctx.program("peak"));
  EXPECT_NE(a, ctx.program("peak", "-DCLPS_TEST_VARIANT=1"));
}

TEST(Runtime, BuildFailureCarriesTheLogAndTheKernelFile) {
  namespace fs = std::filesystem;
  const fs::path dir = fs::temp_directory_path() / ("clps-bad-kernels-" + std::to_string(getpid()));
  fs::create_directories(dir);
  std::ofstream(dir / "common.clh") << cl::kernelSource("common.clh");
  std::ofstream(dir / "broken.cl") << "__kernel void broken(__global float* x) { x[0] = undefined_name; }\n";
  setenv("CLPS_KERNEL_DIR", dir.c_str(), 1);
  try {
    testContext().program("broken");
    unsetenv("CLPS_KERNEL_DIR");
    FAIL() << "a kernel with an undefined identifier built";
  } catch (const cl::BuildError& e) {
    unsetenv("CLPS_KERNEL_DIR");
    EXPECT_EQ(e.code(), CL_BUILD_PROGRAM_FAILURE);
    EXPECT_NE(std::string(e.what()).find("kernels/broken.cl"), std::string::npos) << e.what();
    EXPECT_NE(e.log().find("undefined_name"), std::string::npos) << e.log();
  }
  fs::remove_all(dir);
}

// A warning stays in the program's log, which names the kernel file and line; nothing reaches the
// terminal. (The harness's tear-down checks the embedded families' logs only, so this probe's
// warning does not fail the process.)
TEST(Runtime, CompilerWarningsGoToTheLogNamingFileAndLineNotToTheTerminal) {
  namespace fs = std::filesystem;
  const fs::path dir = fs::temp_directory_path() / ("clps-warning-kernels-" + std::to_string(getpid()));
  fs::create_directories(dir);
  std::ofstream(dir / "common.clh") << cl::kernelSource("common.clh");
  std::ofstream(dir / "warning_probe.cl") << "__kernel void probe(__global int* x) {\n"
                                             "  if (x[0] = 2) x[1] = 1;  /* clang: -Wparentheses, on by default */\n"
                                             "}\n";
  auto& ctx = testContext();
  setenv("CLPS_KERNEL_DIR", dir.c_str(), 1);
  ::testing::internal::CaptureStderr();
  EXPECT_NO_THROW(ctx.program("warning_probe"));
  const std::string printed = ::testing::internal::GetCapturedStderr();
  unsetenv("CLPS_KERNEL_DIR");
  fs::remove_all(dir);
  EXPECT_EQ(printed, "");
  const auto builds = cl::programBuilds();
  ASSERT_FALSE(builds.empty());
  const cl::ProgramBuild& b = builds.back();
  const std::string file = "kernels/" + std::string("warning_probe") + ".cl";  // the temporary folder's, as the log names it
  EXPECT_EQ(b.file, file);
  EXPECT_NE(b.log.find(file + ":2:"), std::string::npos) << b.log;
  EXPECT_NE(b.log.find("warning"), std::string::npos) << b.log;
}

TEST(Runtime, MissingKernelNameIsATypedError) {
  try {
    testContext().kernel("peak", "no_such_kernel");
    FAIL();
  } catch (const cl::Error& e) {
    EXPECT_EQ(e.code(), CL_INVALID_KERNEL_NAME);
    EXPECT_NE(std::string(e.what()).find("no_such_kernel"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("CL_INVALID_KERNEL_NAME"), std::string::npos);
  }
}

TEST(Runtime, LaunchRoundsTheGlobalSizeUpAndKernelsGuardTheTail) {
  auto& ctx = testContext();
  clps::testing::TestRng rng;
  const int n16 = 37;  // not a multiple of the local size 16
  auto a = rng.uniformVector(n16 * 16), b = rng.uniformVector(n16 * 16);
  cl::Buffer da(ctx, a.size() * 4), db(ctx, b.size() * 4);
  da.write(a);
  db.write(b);
  clps::testing::CanaryBuffer out(ctx, a.size());
  cl::Kernel k = ctx.kernel("peak", "triad");
  k.setArgs(out, da, db, 0.5f, n16);
  cl::launch(ctx, k, n16, 16).wait();
  std::vector<double> ref(a.size());
  for (size_t i = 0; i < a.size(); ++i) ref[i] = a[i] + 0.5 * b[i];
  EXPECT_TRUE(clps::testing::compareNear("triad", out.read(), ref, clps::testing::kForwardTol));
  EXPECT_TRUE(out.canaryIntact("triad"));
}

TEST(Runtime, CanaryCatchesAnOverrun) {
  auto& ctx = testContext();
  clps::testing::CanaryBuffer out(ctx, 32);
  cl::Buffer src(ctx, 64 * 4);
  src.fillZero();
  cl::Kernel k = ctx.kernel("peak", "copy");
  k.setArgs(out, src, 3);  // three float16 = 48 floats into a 32-float payload
  cl::launch(ctx, k, 3, 1).wait();
  EXPECT_FALSE(out.canaryIntact("copy"));
}

TEST(Runtime, LaunchRejectsALocalSizeBeyondTheLimits) {
  auto& ctx = testContext();
  cl::Kernel k = ctx.kernel("peak", "copy");
  cl::Buffer buf(ctx, 1024);
  k.setArgs(buf, buf, 1);
  const size_t tooBig = ctx.device().maxWorkGroupSize * 2;
  try {
    cl::launch(ctx, k, tooBig, tooBig);
    FAIL() << "a local size of " << tooBig << " was accepted";
  } catch (const cl::Error& e) {
    EXPECT_EQ(e.code(), CL_INVALID_WORK_GROUP_SIZE);
    EXPECT_NE(std::string(e.what()).find("copy"), std::string::npos);
  }
  EXPECT_THROW(cl::launch(ctx, k, cl::NDRange(16, 16), 16), cl::Error);  // dimension mismatch
}

TEST(Runtime, BufferRoundTripAndBounds) {
  auto& ctx = testContext();
  std::vector<float> v = {1, 2, 3, 4, 5};
  cl::Buffer b(ctx, v.size() * 4);
  b.write(v);
  EXPECT_EQ(b.readAll<float>(), v);
  EXPECT_THROW(b.read<float>(6), clps::Error);
  EXPECT_THROW(cl::Buffer(ctx, 0), clps::Error);
}

TEST(Runtime, EventsCarryProfilingTimes) {
  auto& ctx = testContext();
  cl::Kernel k = ctx.kernel("peak", "fma_peak");
  cl::Buffer out(ctx, 64 * 4);
  k.setArgs(out, 100, 0.999f, 0.001f);
  EXPECT_GT(cl::launch(ctx, k, 64, 16).elapsedNs(), 0.0);
}

TEST(Runtime, PoclCacheDirIsSetToAWritableFolder) {
  testContext();  // opening a device runs listDevices(), which sets POCL_CACHE_DIR when unset
  const char* dir = std::getenv("POCL_CACHE_DIR");
  ASSERT_NE(dir, nullptr);
  EXPECT_TRUE(std::filesystem::is_directory(dir)) << dir;
}

TEST(Runtime, BufferViewsShareMemoryAtAlignedOffsets) {
  auto& ctx = testContext();
  const size_t align = ctx.device().memBaseAddrAlignBytes;
  ASSERT_GE(align, 4u);
  cl::Buffer whole(ctx, 4 * align);
  whole.fillZero();
  cl::Buffer view = whole.view(align, align);
  std::vector<float> ones(align / 4, 1.0f);
  view.write(ones);
  const auto all = whole.readAll<float>();
  EXPECT_EQ(all[align / 4 - 1], 0.0f);
  EXPECT_EQ(all[align / 4], 1.0f);
  EXPECT_EQ(all[2 * align / 4 - 1], 1.0f);
  EXPECT_EQ(all[2 * align / 4], 0.0f);
  EXPECT_THROW(whole.view(3 * align, 2 * align), clps::Error);
}
