// Scenes on disk: the CyclesPS layout written and read back, its error messages, and the test
// suite's fixed definition.
#include <gtest/gtest.h>

#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>

#include "clps/ps/dataset_io.hpp"
#include "clps/render/scene_io.hpp"
#include "support/files.hpp"

using namespace clps::render;
namespace fs = std::filesystem;

namespace {

fs::path tempDir(const std::string& what) { return clps::testing::freshTempDir("render-io-" + what, false); }

RenderedScene tinyScene(bool colour) {
  SceneRequest q;
  q.width = 23, q.height = 19;  // odd, not square
  Rng rng(4);
  SceneSampling sampling;
  sampling.colour = colour;
  q.geometry = suiteShape(SuiteShape::Turtle, 21);
  for (auto& s : q.geometry.shapes) s.material = sampleMaterialField(rng, 0, 0, 10, sampling);
  q.lights = uniformHemisphere(7, 0.5, 2, rng);
  q.colour = colour;
  q.minIntensity = 0.7, q.maxIntensity = 1.3;
  return renderScene(q);
}

}  // namespace

TEST(CyclesPs, WrittenObjectReadsBack) {
  const RenderedScene r = tinyScene(true);
  const fs::path root = tempDir("cycles");
  const fs::path object = root / "PRPS" / "tinyturtle";
  writeCyclesPsObject(object, "specular", r.scene);
  for (const char* f : {"gt_normal.tif", "light.txt", "inboundary.png", "onboundary.png", "images_specular/00000.tif",
                        "images_specular/00006.tif"})
    EXPECT_TRUE(fs::exists(object / f)) << f;
  const auto d = readCyclesPsObject(object, "specular");
  const auto expect = toPhotometricData(r.scene);
  ASSERT_EQ(d.width, 23);
  ASSERT_EQ(d.height, 19);
  ASSERT_EQ(d.numLights(), 7);
  EXPECT_EQ(d.mask, expect.mask);
  for (size_t i = 0; i < d.lights.size(); ++i) EXPECT_NEAR(d.lights[i], expect.lights[i], 2e-6);
  // 16-bit TIFF: values within half a level (of value / intensity, which may exceed 1 and clip:
  // compare where it does not).
  size_t compared = 0;
  const size_t plane = d.pixels();
  for (size_t i = 0; i < d.images.size(); ++i) {
    const size_t j = i / plane;
    float ratio = 0;
    for (int c = 0; c < 3; ++c) ratio = std::max(ratio, r.scene.images[i * 3 + c] / r.scene.intensities[3 * j + c]);
    if (ratio > 0.99f) continue;  // a channel clipped in the TIFF
    EXPECT_NEAR(d.images[i], expect.images[i], 1.0 / 65535 + 1e-6) << i;
    ++compared;
  }
  EXPECT_GT(compared, d.images.size() / 2);
  for (size_t p = 0; p < d.pixels(); ++p) {
    if (!d.mask[p]) continue;
    for (int c = 0; c < 3; ++c) EXPECT_NEAR(d.normals[3 * p + c], expect.normals[3 * p + c], 1e-4);
  }
  // The other image set of the same object sits beside it; rewriting one is refused.
  writeCyclesPsObject(object, "metallic", r.scene);
  EXPECT_NO_THROW(readCyclesPsObject(object, "images_metallic"));
  EXPECT_THROW(writeCyclesPsObject(object, "specular", r.scene), clps::Error);
  fs::remove_all(root);
}

TEST(CyclesPs, BadFoldersNameTheFile) {
  const RenderedScene r = tinyScene(false);
  const fs::path object = tempDir("cycles-bad") / "obj";
  writeCyclesPsObject(object, "diffuse", r.scene);
  try {
    readCyclesPsObject(object, "specular");
    FAIL() << "missing image set accepted";
  } catch (const clps::ps::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("images_specular"), std::string::npos) << e.what();
  }
  std::ofstream(object / "light.txt", std::ios::app) << "0.1 0.2 nan\n";
  try {
    readCyclesPsObject(object, "diffuse");
    FAIL() << "NaN light accepted";
  } catch (const clps::ps::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("light.txt:8"), std::string::npos) << e.what();
  }
  fs::remove(object / "light.txt");
  EXPECT_THROW(readCyclesPsObject(object, "diffuse"), clps::ps::InputError);
  fs::remove_all(object.parent_path());
}

TEST(Suite, HasEighteenFixedScenes) {
  const auto entries = suiteEntries();
  ASSERT_EQ(entries.size(), 18u);
  const auto a = suiteRequest(entries[1], 64, {}), b = suiteRequest(entries[1], 64, {});
  EXPECT_EQ(a.lights.size(), 305u);
  EXPECT_EQ(suiteRequest(entries[0], 64, {}).lights.size(), 17u);
  const auto dil = suiteRequest(entries[2], 64, {});
  ASSERT_EQ(dil.lights.size(), 96u);
  for (const auto& l : dil.lights) EXPECT_LE(angleToViewAxisDegrees(l), 43.01);
  EXPECT_EQ(a.seed, b.seed);
  EXPECT_EQ(renderScene(a).scene.images, renderScene(b).scene.images) << "fixed seeds";
  // The same object and materials under every light set.
  EXPECT_EQ(a.geometry.shapes[0].material.materials[5].roughness,
            suiteRequest(entries[0], 64, {}).geometry.shapes[0].material.materials[5].roughness);
}
