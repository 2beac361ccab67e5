// The capture-like training recipe: dark base colours, painted albedo patterns, the exposure
// that puts the probed brightest value at the drawn level with exact 8-bit quantisation, light
// intensities spread as real rigs', and the light sets of own captures (sparse, one-sided,
// clustered, evenly spread).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <set>

#include "clps/render/lights.hpp"
#include "clps/render/pipeline.hpp"
#include "clps/render/samples.hpp"

using namespace clps::render;

namespace {

double fractionBelow(std::vector<double> v, double x) {
  return static_cast<double>(std::count_if(v.begin(), v.end(), [&](double a) { return a < x; })) / v.size();
}

SceneGenerator smallScenes() {
  SceneGenerator g;
  g.gridSize = 40;
  g.minLights = g.maxLights = 300;
  return g;
}

}  // namespace

TEST(Recipe, BaseColoursReachTheDarkEndOnlyWhenAsked) {
  Rng rng(5);
  std::vector<double> dark, paper;
  for (int i = 0; i < 4000; ++i) {
    dark.push_back(sampleMaterial(MaterialFamily::Mixed, rng, false, {0.02, 0.3}).baseColor[0]);
    paper.push_back(sampleMaterial(MaterialFamily::Mixed, rng, false).baseColor[0]);
  }
  EXPECT_GE(*std::min_element(dark.begin(), dark.end()), 0.02);
  EXPECT_LT(*std::min_element(dark.begin(), dark.end()), 0.025);
  EXPECT_LE(*std::max_element(dark.begin(), dark.end()), 1.0);
  EXPECT_GE(*std::min_element(paper.begin(), paper.end()), 0.05);
  // 30% log-uniform in [0.02, 1]: P(< 0.1) = 0.3 * 0.41 + 0.7 * 0.08 = 0.18; uniform: 0.05.
  EXPECT_NEAR(fractionBelow(dark, 0.1), 0.18, 0.03);
  EXPECT_NEAR(fractionBelow(paper, 0.1), 0.053, 0.015);
}

TEST(Recipe, AlbedoPatternsStayInTheirRangeAndVaryWithinAPatch) {
  Rng rng(11);
  for (int k = 0; k < 60; ++k) {
    const AlbedoPattern p = randomAlbedoPattern(rng);
    ASSERT_GE(p.floor, 0.1f);
    ASSERT_LE(p.floor, 0.6f);
    std::set<float> values;
    float lo = 1, hi = 0;
    for (int y = 0; y < 32; ++y)
      for (int x = 0; x < 32; ++x) {
        const float f = p.factor(static_cast<float>(x), static_cast<float>(y));
        ASSERT_GE(f, p.floor - 1e-6f);
        ASSERT_LE(f, 1.0f + 1e-6f);
        lo = std::min(lo, f), hi = std::max(hi, f);
        values.insert(f);
      }
    if (p.kind != PatternKind::Noise) {
      EXPECT_LE(values.size(), 2u) << "two-tone paint";
    }
    EXPECT_GT(hi - lo, 0.3f * (1 - p.floor)) << "the pattern varies over 32 x 32 px (scale " << p.scale << ")";
  }
  // A one-pixel noise pattern changes the albedo between neighbours of one 5 x 5 patch.
  AlbedoPattern fine;
  fine.kind = PatternKind::Noise, fine.floor = 0.1f, fine.scale = 1, fine.seed = 3;
  int differing = 0;
  for (int x = 0; x < 4; ++x) differing += std::fabs(fine.factor(x, 0) - fine.factor(x + 1, 0)) > 0.1f;
  EXPECT_GE(differing, 2);
  // The field applies it to the base colour.
  MaterialField field;
  field.materials.push_back(Material{});
  field.patterns.push_back(fine);
  EXPECT_FLOAT_EQ(field.at(2, 0).baseColor[0], field.cellMaterial(2, 0).baseColor[0] * fine.factor(2, 0));
  field.materials[0].baseColor = {0.02f, 0.02f, 0.02f};
  EXPECT_FLOAT_EQ(field.at(2, 0).baseColor[0], std::max(kMinPaintedBase, 0.02f * fine.factor(2, 0)));
}

TEST(Recipe, IntensitiesSpanTheDrawnRatio) {
  Rng rng(2);
  const auto in = logUniformIntensities(5000, 10, false, rng);
  float lo = 1e9f, hi = 0;
  for (const auto& v : in) {
    ASSERT_EQ(v[0], v[2]);
    lo = std::min(lo, v[0]), hi = std::max(hi, v[0]);
  }
  EXPECT_GE(lo, 1 / std::sqrt(10.0f) - 1e-6f);
  EXPECT_LE(hi, std::sqrt(10.0f) + 1e-6f);
  EXPECT_GT(hi / lo, 9.5f);
}

// Each candidate pixel's brightest reading under every light, in fractions of full scale.
std::vector<double> brightestReadings(TrainingScene& scene, uint64_t seed, size_t stride = 1) {
  const int n = static_cast<int>(scene.renderedLights().size());
  std::vector<int> all(n);
  for (int j = 0; j < n; ++j) all[j] = j;
  std::vector<float> readings(n);
  Rng rng(seed);
  std::vector<double> out;
  for (size_t p = 0; p < scene.candidates().size(); p += stride) {
    const auto& rc = scene.candidates()[p];
    scene.readPixel(rc[0], rc[1], all.data(), n, rng, readings.data());
    if (scene.sensor().bits == 8) {
      for (float v : readings) EXPECT_EQ(v * 255, std::round(v * 255)) << "exact 8-bit quantisation";
    }
    out.push_back(*std::max_element(readings.begin(), readings.end()));
  }
  std::sort(out.begin(), out.end());
  return out;
}

// Without noise the readings are exact: with every candidate probed, the median of their
// brightest readings is the drawn level (no clipping without noise: saturation is the sensor's).
TEST(Recipe, ExposurePutsTheMedianBrightestReadingAtTheDrawnLevel) {
  SceneGenerator g = smallScenes();
  g.noise = false;
  g.exposureProbePixels = 1 << 20;  // every candidate pixel
  std::vector<double> levels;
  for (uint64_t seed = 1; seed <= 6; ++seed) {
    TrainingScene scene(g, seed);
    const double level = scene.exposureLevel();
    ASSERT_GE(level, g.minExposureLevel);
    ASSERT_LE(level, g.maxExposureLevel);
    const auto b = brightestReadings(scene, seed);
    EXPECT_NEAR(b[b.size() / 2], level, 1e-4 * level) << "scene " << seed;
    levels.push_back(level);
  }
  EXPECT_GT(*std::max_element(levels.begin(), levels.end()) / *std::min_element(levels.begin(), levels.end()), 1.5);
}

// At a low level in 8 bits, readings are exact multiples of 1/255 and many pixels keep only a
// handful of grey levels at their brightest, as DiLiGenT's 8-bit pot1 crop does.
TEST(Recipe, LowExposureEightBitScenesLeaveFewGreyLevels) {
  SceneGenerator g = smallScenes();
  g.minExposureLevel = g.maxExposureLevel = 0.05;
  g.eightBitChance = 1;
  std::vector<double> levels;
  for (uint64_t seed = 1; seed <= 6; ++seed) {
    TrainingScene scene(g, seed);
    ASSERT_EQ(scene.sensor().bits, 8);
    for (double v : brightestReadings(scene, seed, 5)) levels.push_back(v * 255);
  }
  std::sort(levels.begin(), levels.end());
  const double median = levels[levels.size() / 2];
  std::cout << "per-pixel brightest grey level: 10th " << levels[levels.size() / 10] << ", median " << median
            << ", 90th " << levels[levels.size() * 9 / 10] << "\n";
  EXPECT_LE(median, 16);  // 5% of 255 is 12.75; the probe is a sample, and noise adds a little
  EXPECT_GT(fractionBelow(levels, 10), 0.2) << "a fifth of the pixels below 10 levels";
}

// The default recipe's spread of exposures, for the record (and a loose check that it covers
// both DiLiGenT's 8-bit crops: pot1's per-pixel brightest 10th / 50th / 90th percentiles are
// 7 / 17 / 27 levels, cat's 18 / 37 / 63).
TEST(Recipe, DefaultExposuresCoverDarkAndBrightCaptures) {
  SceneGenerator g = smallScenes();
  g.eightBitChance = 1;
  std::vector<double> medians;
  for (uint64_t seed = 1; seed <= 24; ++seed) {
    TrainingScene scene(g, seed);
    const auto b = brightestReadings(scene, seed, 9);
    medians.push_back(b[b.size() / 2] * 255);
  }
  std::sort(medians.begin(), medians.end());
  std::cout << "scenes' median brightest level: 10th " << medians[medians.size() / 10] << ", median "
            << medians[medians.size() / 2] << ", 90th " << medians[medians.size() * 9 / 10] << "\n";
  EXPECT_LT(medians[medians.size() / 10], 17);
  EXPECT_GT(medians[medians.size() * 9 / 10], 37);
}

TEST(Recipe, SpreadLightsAreFarthestPointSelections) {
  const auto dirs = uniformCap(200, 60, 0);
  std::vector<int> all(dirs.size());
  for (size_t j = 0; j < all.size(); ++j) all[j] = static_cast<int>(j);
  const auto chosen = spreadLights(dirs, all, 10);
  ASSERT_EQ(chosen.size(), 10u);
  EXPECT_EQ(chosen[0], 0);
  EXPECT_EQ(std::set<int>(chosen.begin(), chosen.end()).size(), 10u);
  // Every chosen light is at least as far from the others as a random draw's closest pair.
  auto closestPair = [&](const std::vector<int>& s) {
    double best = 1e9;
    for (size_t a = 0; a < s.size(); ++a)
      for (size_t b = a + 1; b < s.size(); ++b) best = std::min(best, std::acos(std::min(1.0, static_cast<double>(dirs[s[a]].dot(dirs[s[b]])))));
    return best;
  };
  const double spread = closestPair(chosen);
  Rng rng(1);
  int beaten = 0;
  for (int t = 0; t < 50; ++t) {
    std::vector<int> random = all;
    for (size_t i = random.size(); i > 1; --i) std::swap(random[i - 1], random[static_cast<size_t>(rng.uniform() * i)]);
    random.resize(10);
    beaten += closestPair(random) >= spread;
  }
  EXPECT_EQ(beaten, 0);
  EXPECT_EQ(spreadLights(dirs, {3, 4}, 5), (std::vector<int>{3, 4}));
  // A rig that repeats directions (two images per lamp position): each candidate once, the
  // distinct directions first; before, the first candidate came back once the others ran out.
  const std::vector<Vec3> twice = {dirs[0], dirs[1], dirs[2], dirs[0], dirs[1], dirs[2]};
  const auto four = spreadLights(twice, {0, 1, 2, 3, 4, 5}, 4);
  ASSERT_EQ(four.size(), 4u);
  EXPECT_EQ(std::set<int>(four.begin(), four.end()).size(), 4u);
  std::set<int> firstThreeDirections;
  for (int i = 0; i < 3; ++i) firstThreeDirections.insert(four[i] % 3);
  EXPECT_EQ(firstThreeDirections.size(), 3u);
}

TEST(Recipe, LightSetsCoverSparseOneSidedAndClusteredRigs) {
  Rng rng(9);
  const auto dirs = uniformHemisphere(1100, 0.3, 2, rng);
  Augmentation aug;
  int sparse = 0, oneSided = 0, total = 0;
  std::vector<double> counts;
  for (int i = 0; i < 2000; ++i) {
    const auto d = drawAugmentation(rng, dirs, aug);
    const int n = static_cast<int>(d.lights.size());
    ASSERT_GE(n, aug.minLights);
    ASSERT_LE(n, aug.maxLights);
    ASSERT_EQ(std::set<int>(d.lights.begin(), d.lights.end()).size(), d.lights.size());
    counts.push_back(n);
    sparse += n <= 16;
    // One side: the mean direction's image-plane part is long compared with the spread.
    double mx = 0, my = 0;
    for (int j : d.lights) mx += dirs[j].x, my += dirs[j].y;
    mx /= n, my /= n;
    oneSided += std::hypot(mx, my) > 0.3;
    ++total;
  }
  std::sort(counts.begin(), counts.end());
  std::cout << "lights per sample: 10th " << counts[counts.size() / 10] << ", median " << counts[counts.size() / 2]
            << ", 90th " << counts[counts.size() * 9 / 10] << "; <= 16 lights " << sparse << ", off-centre " << oneSided
            << " of " << total << "\n";
  EXPECT_GT(sparse, total / 10);
  EXPECT_GT(oneSided, total / 10);
  EXPECT_GT(counts[counts.size() * 9 / 10], 300);
  // The paper's setting keeps every light below 90 degrees.
  Augmentation all;
  all.useAllLights();
  EXPECT_EQ(drawAugmentation(rng, dirs, all).lights.size(), dirs.size());
}
