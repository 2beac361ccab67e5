// Training samples cut from objects on disk (CapturedObjects): the checks that reject objects a
// sample cannot come from, determinism, and that a sample is the observation-map patch of a real
// pixel of the object with that pixel's ground-truth normal, rotated like the lights.
#include <gtest/gtest.h>

#include <cmath>

#include "clps/render/captured.hpp"
#include "clps/render/pipeline.hpp"
#include "clps/runtime/error.hpp"

using namespace clps;
using namespace clps::render;

namespace {

// A Lambertian bump z = -(0.04 x^2 + 0.002 x^3 + 0.075 y^2) (no rotation about the view axis maps
// its normal field onto itself, so a target normal identifies its pixel and rotation), within 10 px of the centre of a 25 x 25 image, under `lights` lights spread
// over the upper hemisphere, with its exact normals as ground truth.
ps::PhotometricData sphere(int lights, const std::string& name = "sphere") {
  ps::PhotometricData d;
  d.name = name;
  d.width = d.height = 25;
  d.mask.assign(d.pixels(), 0);
  d.normals.assign(3 * d.pixels(), 0.0f);
  for (int j = 0; j < lights; ++j) {
    const double z = 0.2 + 0.8 * (j + 0.5) / lights, phi = 2.39996323 * j, r = std::sqrt(1 - z * z);
    d.lights.insert(d.lights.end(), {static_cast<float>(r * std::cos(phi)), static_cast<float>(r * std::sin(phi)), static_cast<float>(z)});
  }
  d.images.assign(static_cast<size_t>(lights) * d.pixels(), 0.0f);
  for (int row = 0; row < d.height; ++row)
    for (int col = 0; col < d.width; ++col) {
      const double px = col - 12, py = -(row - 12);
      if (px * px + py * py >= 100) continue;
      const double nx = 0.08 * px + 0.006 * px * px, ny = 0.15 * py, len = std::sqrt(nx * nx + ny * ny + 1);
      const double x = nx / len, y = ny / len, z = 1 / len;
      const size_t i = static_cast<size_t>(row) * d.width + col;
      d.mask[i] = 1;
      d.normals[3 * i] = static_cast<float>(x), d.normals[3 * i + 1] = static_cast<float>(y), d.normals[3 * i + 2] = static_cast<float>(z);
      for (int j = 0; j < lights; ++j)
        d.images[j * d.pixels() + i] =
            static_cast<float>(0.7 * std::max(0.0, x * d.lights[3 * j] + y * d.lights[3 * j + 1] + z * d.lights[3 * j + 2]));
    }
  return d;
}

}  // namespace

TEST(CapturedObjects, RejectsObjectsASampleCannotComeFrom) {
  Augmentation aug;  // at least 8 lights per sample
  try {
    CapturedObjects({sphere(6, "few-lights")}, aug);
    FAIL() << "no error";
  } catch (const clps::Error& e) {
    EXPECT_NE(std::string(e.what()).find("few-lights: 6 lights, fewer than a training sample needs (8)"), std::string::npos)
        << e.what();
  }
  auto noTruth = sphere(60, "no-truth");
  noTruth.normals.clear();
  try {
    CapturedObjects({noTruth}, aug);
    FAIL() << "no error";
  } catch (const clps::Error& e) {
    EXPECT_NE(std::string(e.what()).find("no-truth: no ground-truth normals"), std::string::npos) << e.what();
  }
  EXPECT_THROW(CapturedObjects({}, aug), clps::Error);
}

TEST(CapturedObjects, ASampleIsThePatchOfAPixelWithItsNormalRotatedLikeTheLights) {
  const ps::PhotometricData d = sphere(80);
  Augmentation aug;
  aug.minScale = aug.maxScale = 1;
  const CapturedObjects objects({d}, aug);
  const ps::MapGeometry g{16, 3};
  std::vector<float> maps(g.patchFloats()), again(g.patchFloats());
  int checked = 0, rotated = 0;
  for (uint64_t seed = 1; seed <= 40; ++seed) {
    float n[3], m[3];
    objects.makeSample(seed, g, aug, maps.data(), n);
    objects.makeSample(seed, g, aug, again.data(), m);
    ASSERT_EQ(maps, again) << "not deterministic";
    EXPECT_NEAR(n[0] * n[0] + n[1] * n[1] + n[2] * n[2], 1.0, 1e-5);
    // The pixel whose ground truth, rotated by one of the 12 view rotations, is the target.
    bool found = false;
    for (int k = 0; k < 12 && !found; ++k) {
      const auto rot = ps::ViewRotation::ofDegrees(30.0 * k);
      for (int row = 0; row < d.height && !found; ++row)
        for (int col = 0; col < d.width && !found; ++col) {
          const size_t i = static_cast<size_t>(row) * d.width + col;
          if (!d.mask[i]) continue;
          const auto r = ps::rotateAboutViewAxis(&d.normals[3 * i], rot);
          if (std::abs(r[0] - n[0]) + std::abs(r[1] - n[1]) + std::abs(r[2] - n[2]) > 1e-5) continue;
          found = true;
          rotated += k != 0;
          // With the identity rotation, each non-empty cell of the centre map holds the
          // pixel's value under one of the lights falling in that cell (collisions: any of them).
          if (k == 0) {
            const auto cells = ps::lightCells(d.lights, g.w);
            const size_t centre = (static_cast<size_t>(g.b / 2) * g.b + g.b / 2) * g.mapFloats();
            for (size_t c = 0; c < g.mapFloats(); ++c) {
              if (maps[centre + c] == 0) continue;
              bool match = false;
              for (int j = 0; j < d.numLights(); ++j)
                match |= cells[j] == static_cast<int>(c) && std::abs(d.images[j * d.pixels() + i] - maps[centre + c]) < 1e-6f;
              EXPECT_TRUE(match) << "cell " << c << " holds " << maps[centre + c];
            }
            ++checked;
          }
        }
    }
    EXPECT_TRUE(found) << "seed " << seed << ": the target is no pixel's rotated ground truth";
  }
  EXPECT_GT(rotated, 20);
  EXPECT_GT(checked, 0);
}

TEST(CapturedObjects, FeedThePipelineDeterministically) {
  PipelineConfig c;
  c.seed = 3;
  c.batchSize = 6;
  c.scenesPerBlock = 2, c.samplesPerScene = 4;
  c.maps = {16, 3};
  c.captured = std::make_shared<CapturedObjects>(std::vector<ps::PhotometricData>{sphere(60, "a"), sphere(70, "b")}, c.augmentation);
  PipelineConfig two = c;
  c.threads = 1, two.threads = 2;
  BatchPipeline a(c), b(two);
  for (int k = 0; k < 3; ++k) {
    const Batch x = a.next(), y = b.next();
    EXPECT_EQ(x.maps, y.maps);
    EXPECT_EQ(x.normals, y.normals);
  }
  std::vector<float> maps(c.maps.patchFloats());
  float n[3];
  BatchPipeline::sampleAt(c, 13, maps.data(), n);  // sample 13 = batch 2, item 1
  BatchPipeline resumed(c, 2);
  const Batch z = resumed.next();
  EXPECT_EQ(std::vector<float>(z.normals.begin() + 3, z.normals.begin() + 6), std::vector<float>(n, n + 3));
}
