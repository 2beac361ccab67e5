// The training-data pipeline: bit-identical batches whatever the thread count, exact resumption,
// disjoint validation stream, the augmentation's ranges, and consistency of the rotated maps
// with the rotated target normal.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <memory>

#include "clps/render/pipeline.hpp"
#include "clps/runtime/error.hpp"

using namespace clps::render;

namespace {

PipelineConfig smallConfig() {
  PipelineConfig c;
  c.seed = 42;
  c.batchSize = 5;  // does not divide the block: batches straddle blocks
  c.scenesPerBlock = 3;
  c.samplesPerScene = 4;
  c.maps.w = 24, c.maps.b = 3;
  c.scenes.gridSize = 40;
  c.scenes.minLights = 150, c.scenes.maxLights = 200;
  c.augmentation.maxLights = 120;
  return c;
}

int nonZero(const float* map, size_t n) {
  int k = 0;
  for (size_t i = 0; i < n; ++i) k += map[i] != 0;
  return k;
}

}  // namespace

TEST(Pipeline, BatchesAreIdenticalWhateverTheThreadCount) {
  PipelineConfig one = smallConfig(), three = smallConfig();
  one.threads = 1, three.threads = 3;
  BatchPipeline a(one), b(three);
  for (int k = 0; k < 5; ++k) {
    const Batch x = a.next(), y = b.next();
    ASSERT_EQ(x.index, k);
    ASSERT_EQ(y.index, k);
    EXPECT_EQ(x.maps, y.maps) << "batch " << k;
    EXPECT_EQ(x.normals, y.normals) << "batch " << k;
  }
}

TEST(Pipeline, ResumesExactlyAtAnyBatch) {
  BatchPipeline full(smallConfig());
  std::vector<Batch> batches;
  for (int k = 0; k < 6; ++k) batches.push_back(full.next());
  BatchPipeline resumed(smallConfig(), 4);
  EXPECT_EQ(resumed.nextBatchIndex(), 4);
  const Batch b4 = resumed.next(), b5 = resumed.next();
  EXPECT_EQ(b4.maps, batches[4].maps);
  EXPECT_EQ(b5.normals, batches[5].normals);
  // And every sample is what sampleAt computes alone.
  const auto& c = smallConfig();
  std::vector<float> maps(c.maps.patchFloats()), normal(3);
  for (int s : {0, 7, 13, 29}) {
    BatchPipeline::sampleAt(c, s, maps.data(), normal.data());
    const Batch& b = batches[s / c.batchSize];
    const size_t j = s % c.batchSize;
    EXPECT_TRUE(std::equal(maps.begin(), maps.end(), b.maps.begin() + j * c.maps.patchFloats())) << "sample " << s;
    EXPECT_EQ(normal[0], b.normals[3 * j]);
  }
}

// Data-parallel training: the ranks' slices of every batch, put side by side, are the batch of
// one pipeline, also from a resume point (slices here straddle blocks, and some blocks lie in
// one slice only).
TEST(Pipeline, SlicesOfEveryBatchTogetherAreTheWholeBatch) {
  PipelineConfig whole = smallConfig();
  whole.batchSize = 6;
  BatchPipeline full(whole, 1);
  std::vector<std::unique_ptr<BatchPipeline>> slices;
  for (int r = 0; r < 3; ++r) {
    PipelineConfig c = whole;
    c.sliceBegin = 2 * r, c.sliceSize = 2;
    slices.push_back(std::make_unique<BatchPipeline>(c, 1));
  }
  const size_t patch = whole.maps.patchFloats();
  for (int k = 1; k < 6; ++k) {
    const Batch b = full.next();
    for (int r = 0; r < 3; ++r) {
      const Batch s = slices[r]->next();
      ASSERT_EQ(s.size, 2);
      EXPECT_TRUE(std::equal(s.maps.begin(), s.maps.end(), b.maps.begin() + 2 * r * patch)) << "batch " << k << " slice " << r;
      EXPECT_TRUE(std::equal(s.normals.begin(), s.normals.end(), b.normals.begin() + 6 * r)) << "batch " << k << " slice " << r;
    }
  }
  PipelineConfig outside = whole;
  outside.sliceBegin = 5, outside.sliceSize = 2;
  EXPECT_THROW(BatchPipeline{outside}, clps::Error);
}

TEST(Pipeline, SeedsAndStreamsGiveDifferentData) {
  PipelineConfig other = smallConfig();
  other.seed = 43;
  PipelineConfig validation = smallConfig();
  validation.stream = Stream::Validation;
  const Batch a = BatchPipeline(smallConfig()).next(), b = BatchPipeline(other).next(),
              v = BatchPipeline(validation).next();
  EXPECT_NE(a.maps, b.maps);
  EXPECT_NE(a.maps, v.maps);
  EXPECT_NE(a.normals, v.normals);
  EXPECT_NE(sceneSeed(1, Stream::Training, 0), sceneSeed(1, Stream::Validation, 0));
}

TEST(Pipeline, SamplesFollowTheAugmentationRanges) {
  PipelineConfig c = smallConfig();
  c.maps.w = 48, c.maps.b = 5;
  c.batchSize = 24;
  c.scenes.minLights = c.scenes.maxLights = 1000;
  c.augmentation = Augmentation{};
  BatchPipeline p(c);
  const Batch b = p.next();
  const size_t map = c.maps.mapFloats(), patch = c.maps.patchFloats();
  int maxCentre = 0, minCentre = 1 << 30, dark = 0;
  for (int s = 0; s < b.size; ++s) {
    const float* n = &b.normals[3 * s];
    EXPECT_NEAR(n[0] * n[0] + n[1] * n[1] + n[2] * n[2], 1.0, 1e-5);
    EXPECT_GE(n[2], 0.0f);
    const float* centre = &b.maps[s * patch + (2 * 5 + 2) * map];
    const int k = nonZero(centre, map);
    maxCentre = std::max(maxCentre, k), minCentre = std::min(minCentre, k);
    for (size_t i = 0; i < patch; ++i) ASSERT_TRUE(std::isfinite(b.maps[s * patch + i]));
    // Readings are >= 0. The centre pixel is never interpolated (neighbours of rotated samples
    // are bicubic and may undershoot), so its map must be.
    for (size_t i = 0; i < map; ++i) ASSERT_GE(centre[i], 0.0f);
    // A dark pixel under a few lights may read 0 in all of them (8 bits at a low exposure).
    dark += *std::max_element(centre, centre + map) == 0.0f;
  }
  // At most 1000 lights, from 8 (a few may share a cell, and shadowed ones read ~0).
  EXPECT_LE(maxCentre, 1000);
  EXPECT_GE(maxCentre, 100);
  EXPECT_LE(dark, b.size / 4);
  // The paper's validation setting: every light below 90 degrees.
  PipelineConfig v = PipelineConfig::validation(1);
  v.augmentation.useAllLights();
  v.batchSize = 4, v.scenesPerBlock = 2, v.samplesPerScene = 2;
  v.scenes.minLights = v.scenes.maxLights = 600;
  BatchPipeline vp(v);
  const Batch vb = vp.next();
  for (int s = 0; s < vb.size; ++s)
    EXPECT_GT(nonZero(&vb.maps[s * patch + 12 * map], map), 300) << "validation keeps all lights";
}

// Lambertian scenes without shadows, inter-reflections, ambient, noise or calibration error:
// each centre map holds albedo * max(0, n.l) over the cells of the rotated lights, so a least-
// squares fit over its lit cells must return the (rotated) target normal, up to the cell
// quantisation (about 1.2 degrees at w = 48).
TEST(Pipeline, RotatedMapsAgreeWithTheRotatedTargetNormal) {
  PipelineConfig c;
  c.seed = 7;
  c.batchSize = 48;
  c.scenesPerBlock = 8, c.samplesPerScene = 6;
  c.scenes.gridSize = 48;
  c.scenes.sampling.family = MaterialFamily::Lambertian;
  c.scenes.render.castShadows = false;
  c.scenes.render.interreflections = false;
  c.scenes.maxAmbient = 0;
  c.scenes.noise = false;
  c.scenes.calibrationDirectionDegrees = 0, c.scenes.calibrationIntensity = 0;
  c.augmentation.minAngle = 60;
  BatchPipeline p(c);
  const Batch b = p.next();
  const int w = c.maps.w;
  const size_t map = c.maps.mapFloats(), patch = c.maps.patchFloats();
  std::vector<double> errors;
  for (int s = 0; s < b.size; ++s) {
    const float* centre = &b.maps[s * patch + 12 * map];
    // Normal equations of the least-squares fit  value = albedo * n . l  over the lit cells.
    Eigen::Matrix3d ata = Eigen::Matrix3d::Zero();
    Eigen::Vector3d atb = Eigen::Vector3d::Zero();
    int lit = 0;
    for (int v = 0; v < w; ++v)
      for (int u = 0; u < w; ++u) {
        const float val = centre[v * w + u];
        if (val <= 1e-4f) continue;
        const double x = 2.0 * u / (w - 1) - 1, y = 2.0 * v / (w - 1) - 1, z2 = 1 - x * x - y * y;
        if (z2 <= 0) continue;
        const Eigen::Vector3d l(x, y, std::sqrt(z2));
        ata += l * l.transpose();
        atb += val * l;
        ++lit;
      }
    if (lit < 20) continue;
    const Eigen::Vector3d g = ata.ldlt().solve(atb).normalized();
    const Eigen::Vector3d t(b.normals[3 * s], b.normals[3 * s + 1], b.normals[3 * s + 2]);
    errors.push_back(std::acos(std::min(1.0, g.dot(t))) * 180 / M_PI);
  }
  ASSERT_GE(errors.size(), 30u);
  std::sort(errors.begin(), errors.end());
  // The median sample is a smooth surface point; edge pixels (mixed normals) make the tail.
  EXPECT_LT(errors[errors.size() / 2], 2.0) << "median degrees";
  std::cout << "median " << errors[errors.size() / 2] << " deg over " << errors.size() << " samples\n";
}

TEST(Pipeline, RejectsBadConfigurations) {
  PipelineConfig c = smallConfig();
  c.maps.b = 4;
  EXPECT_THROW(BatchPipeline{c}, clps::Error);
  c = smallConfig();
  c.batchSize = 0;
  EXPECT_THROW(BatchPipeline{c}, clps::Error);
  // A grid too small for the samples' margin is refused before any worker thread starts (it used
  // to crash one); the smallest allowed grid renders.
  for (int grid : {0, SceneGenerator::kMinGridSize - 1}) {
    c = smallConfig();
    c.scenes.gridSize = grid;
    try {
      BatchPipeline p{c};
      ADD_FAILURE() << "grid " << grid << " accepted";
    } catch (const clps::Error& e) {
      EXPECT_NE(std::string(e.what()).find("scene grid must be at least"), std::string::npos) << e.what();
    }
  }
  c = smallConfig();
  c.scenes.gridSize = SceneGenerator::kMinGridSize;
  BatchPipeline smallest{c};
  Batch b;
  smallest.next(b);
  EXPECT_EQ(b.normals.size(), size_t(3) * c.batchSize);
}
