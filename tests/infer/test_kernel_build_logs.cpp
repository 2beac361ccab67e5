// Every kernel family compiles without a word from the compiler, with the options the tools build
// it with: the program of every op clps-infer and clps-eval run (both estimator paths, both
// heat-map decodings, the shipped model), of clps-train's step (the default model and batch, the
// weight average, the validation's decoders) and clps-bench's FMA probe, on this device with its
// row of the device table (the gpu-class run: the GPU row). Every build's log must be empty; a
// failure prints the log, whose lines name the kernel file and line. With CLPS_REBUILD_DEVICE set
// (a device selector, the "oclgrind" label: Oclgrind beside PoCL), the same programs, option for
// option, are built once more on that device and checked the same way.
// CLPS_TEST_LABEL_DEVICE
#include <cmath>
#include <cstdlib>
#include <set>

#include "clps/infer/unet4d_estimator.hpp"
#include "clps/nn/activation.hpp"
#include "clps/nn/conv2d.hpp"
#include "clps/nn/heatmap.hpp"
#include "clps/nn/training_step.hpp"
#include "clps/nn/weight_average.hpp"
#include "clps/runtime/kernel_sources.hpp"
#include "support/harness.hpp"

using namespace clps;
using clps::testing::testContext;

namespace {

// PoCL answers a cached build with an empty log, warnings or not: compile everything afresh.
[[maybe_unused]] const bool kNoPoclCache = setenv("POCL_KERNEL_CACHE", "0", 1) == 0;

// A small Lambertian sphere (about 50 pixels) under 24 lights.
ps::PhotometricData smallSphere() {
  ps::PhotometricData d;
  d.name = "build-log sphere";
  d.width = d.height = 9;
  const int lights = 24;
  for (int j = 0; j < lights; ++j) {
    const double z = 0.5 + 0.5 * j / lights, phi = 2.4 * j, r = std::sqrt(1 - z * z);
    d.lights.insert(d.lights.end(), {float(r * std::cos(phi)), float(r * std::sin(phi)), float(z)});
  }
  d.mask.assign(d.pixels(), 0);
  d.images.assign(d.pixels() * lights, 0.f);
  for (int row = 0; row < d.height; ++row)
    for (int col = 0; col < d.width; ++col) {
      const double x = (col - 4) / 4.5, y = -(row - 4) / 4.5, rr = x * x + y * y;
      if (rr >= 0.9) continue;
      const size_t p = static_cast<size_t>(row) * d.width + col;
      d.mask[p] = 1;
      const double n[3] = {x, y, std::sqrt(1 - rr)};
      for (int j = 0; j < lights; ++j) {
        const float* l = &d.lights[3 * j];
        d.images[j * d.pixels() + p] = float(std::max(0.0, n[0] * l[0] + n[1] * l[1] + n[2] * l[2]));
      }
    }
  return d;
}

// The builds with a non-empty log, each with its file, options and log.
std::string unclean(const std::vector<cl::ProgramBuild>& builds, const std::string& device) {
  std::string out;
  for (const auto& b : builds)
    if (!b.log.empty()) out += "\n" + b.file + " on " + device + ", options \"" + b.extraOptions + "\":\n" + b.log + "\n";
  return out;
}

}  // namespace

TEST(KernelBuildLogs, EveryFamilyCompilesWithAnEmptyLogWithTheToolsOptions) {
  auto& ctx = testContext();
  const size_t before = cl::programBuilds().size();
  const auto model = nn::ModelFile::load(infer::defaultModelPath());
  const ps::PhotometricData data = smallSphere();
  for (bool perPatch : {false, true})
    for (auto decoding : {nn::HeatmapDecoding::CentreOfMass, nn::HeatmapDecoding::LogParabola}) {
      infer::UNet4dOptions o;
      o.perPatch = perPatch;
      o.decoding = decoding;
      infer::UNet4dEstimator(ctx, model, o).estimateEnsembles(data, {1, 4});
    }
  {
    const int batch = 128;  // clps-train's default (TrainerOptions::batch)
    nn::TrainingStep step(ctx, model.config, batch);
    nn::WeightAverage average(ctx, step.net().deviceParameterCount(), 0.999, true);
    for (auto decoding : {nn::HeatmapDecoding::CentreOfMass, nn::HeatmapDecoding::LogParabola})
      nn::HeatmapDecoder decoder(ctx, batch, model.config.w, decoding);
  }
  // What --conv winograd adds where the row runs the direct kernels (the GPU row): a U-Net shape's.
  cl::Context winograd(ctx.device(), cl::convAlgorithmOverrides("winograd"));
  nn::Conv2d(winograd, nn::Conv2dShape{2, 16, 16, 32, 32, 3, true});
  // clps-bench's FMA probe (bench/harness.cpp: the CPU's native width, else 16) and its other kernels.
  ctx.program("peak", "-DPEAK_VEC=" + std::to_string(ctx.device().deviceClass == cl::DeviceClass::Cpu
                                                          ? ctx.device().nativeFloatLanes() : 16));
  ctx.program("peak");

  const auto all = cl::programBuilds();
  const std::vector<cl::ProgramBuild> builds(all.begin() + static_cast<std::ptrdiff_t>(before), all.end());
  std::set<std::string> built;
  for (const auto& b : builds) built.insert(b.family);
  for (const auto& family : cl::kernelFamilies()) EXPECT_TRUE(built.count(family)) << "kernels/" << family << ".cl was not built";
  std::cout << "[clps test] " << builds.size() << " programs built on " << ctx.device().label() << "\n";
  EXPECT_EQ(unclean(builds, ctx.device().label()), "");

  const char* rebuild = std::getenv("CLPS_REBUILD_DEVICE");
  if (!rebuild || !*rebuild) return;
  const auto other = cl::selectDevice(rebuild).device;
  ASSERT_NE(other.label(), ctx.device().label()) << "CLPS_REBUILD_DEVICE=" << rebuild << " selects the test's own device";
  cl::Context second(other);
  const size_t mark = cl::programBuilds().size();
  for (const auto& b : builds) second.program(b.family, b.extraOptions);
  const auto again = cl::programBuilds();
  const std::vector<cl::ProgramBuild> rebuilt(again.begin() + static_cast<std::ptrdiff_t>(mark), again.end());
  std::cout << "[clps test] " << rebuilt.size() << " programs rebuilt on " << other.label() << "\n";
  EXPECT_EQ(unclean(rebuilt, other.label()), "");
}
