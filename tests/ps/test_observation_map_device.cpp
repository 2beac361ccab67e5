// Observation maps on the device (kernels/observation_map.cl) against the scalar reference
// (src/ps/observation_map.cpp): patches and dense tiles, rotated and not, light subsets, odd
// sizes, batch 1; quarter turns exactly equal to the index permutation; no write past the output.
// CLPS_TEST_LABEL_DEVICE
#include <gtest/gtest.h>

#include <cmath>

#include "clps/ps/device_observation_map.hpp"
#include "clps/ps/observation_map.hpp"
#include "support/harness.hpp"

using namespace clps;
using namespace clps::ps;
using namespace clps::testing;

namespace {

PhotometricData randomData(TestRng& rng, int width, int height, int lights) {
  PhotometricData d;
  d.width = width;
  d.height = height;
  d.images = rng.uniformVector(static_cast<size_t>(lights) * width * height, 0.f, 2.f);
  d.mask.assign(static_cast<size_t>(width) * height, 1);
  for (size_t p = 3; p < d.mask.size(); p += 5) d.mask[p] = 0;
  for (int j = 0; j < lights; ++j) {
    float x, y;
    do {
      x = rng.uniform(), y = rng.uniform();
    } while (x * x + y * y > 0.95f);
    d.lights.insert(d.lights.end(), {x, y, std::sqrt(1 - x * x - y * y)});
  }
  return d;
}

std::vector<float> referencePatches(const PhotometricData& d, const std::vector<std::array<int, 2>>& centres,
                                    const MapGeometry& g, const ViewRotation& r, const std::vector<int>& subset = {}) {
  std::vector<float> out(centres.size() * g.patchFloats());
  for (size_t n = 0; n < centres.size(); ++n)
    buildPatch(d, centres[n][0], centres[n][1], g, r, out.data() + n * g.patchFloats(), subset);
  return out;
}

}  // namespace

TEST(ObservationMapDevice, PatchesMatchTheReferenceAtSeveralAnglesAndSizes) {
  TestRng rng;
  const auto d = randomData(rng, 23, 17, 37);
  for (const MapGeometry g : {MapGeometry{48, 5}, MapGeometry{13, 3}, MapGeometry{7, 1}}) {
    DeviceObservationMaps dev(testContext(), d, g);
    for (const double deg : {0.0, 90.0, 270.0, 21.2, -137.0}) {
      SCOPED_TRACE("w " + std::to_string(g.w) + " b " + std::to_string(g.b) + " angle " + std::to_string(deg));
      const ViewRotation r = ViewRotation::ofDegrees(deg);
      dev.setLights(r);
      // Batch 1 and an odd batch including border pixels and a pixel outside the mask.
      for (const std::vector<std::array<int, 2>>& centres :
           {std::vector<std::array<int, 2>>{{8, 11}}, std::vector<std::array<int, 2>>{{0, 0}, {16, 22}, {5, 1}, {9, 9}, {12, 3}, {1, 20}, {7, 7}}}) {
        CanaryBuffer out(testContext(), centres.size() * g.patchFloats());
        dev.patches(centres, r, out.buffer()).wait();
        EXPECT_TRUE(compareNear("obs_patches", out.read(), referencePatches(d, centres, g, r), kForwardTol));
        EXPECT_TRUE(out.canaryIntact("obs_patches"));
      }
    }
  }
}

TEST(ObservationMapDevice, LightSubsetFollowsItsOrder) {
  TestRng rng;
  const auto d = randomData(rng, 11, 9, 40);
  const MapGeometry g{9, 3};  // a small map: many collisions, so the order matters
  DeviceObservationMaps dev(testContext(), d, g);
  const std::vector<int> subset = {5, 39, 0, 17, 17, 2, 33, 21, 8};
  const ViewRotation r = ViewRotation::ofDegrees(33);
  dev.setLights(r, subset);
  const std::vector<std::array<int, 2>> centres = {{4, 4}, {8, 10}, {0, 5}};
  EXPECT_TRUE(compareNear("obs_patches subset", dev.patches(centres, r), referencePatches(d, centres, g, r, subset), kForwardTol));
}

TEST(ObservationMapDevice, QuarterTurnsAreExactlyTheIndexPermutation) {
  TestRng rng;
  const auto d = randomData(rng, 19, 15, 50);
  const MapGeometry g{48, 5};
  DeviceObservationMaps dev(testContext(), d, g);
  const std::vector<std::array<int, 2>> centres = {{7, 9}, {1, 1}, {13, 17}};
  dev.setLights({});
  const auto base = dev.patches(centres, {});
  const ViewRotation quarter = ViewRotation::ofDegrees(90);
  dev.setLights(quarter);
  const auto rotated = dev.patches(centres, quarter);
  const int b = g.b, w = g.w;
  size_t mismatches = 0;
  for (size_t n = 0; n < centres.size(); ++n)
    for (int i = 0; i < b; ++i)
      for (int k = 0; k < b; ++k)
        for (int v = 0; v < w; ++v)
          for (int u = 0; u < w; ++u) {
            // Spatial axes turn one way, map axes the other (derivation in test_observation_map.cpp).
            const size_t from = (((n * b + k) * b + (b - 1 - i)) * w + (w - 1 - u)) * w + v;
            const size_t to = (((n * b + i) * b + k) * w + v) * w + u;
            mismatches += rotated[to] != base[from];
          }
  EXPECT_EQ(mismatches, 0u);
}

TEST(ObservationMapDevice, DenseTileMatchesTheReference) {
  TestRng rng;
  const auto d = randomData(rng, 31, 21, 29);
  const MapGeometry g{48, 5};
  DeviceObservationMaps dev(testContext(), d, g);
  for (const double deg : {0.0, 90.0, 47.0}) {
    SCOPED_TRACE("angle " + std::to_string(deg));
    const ViewRotation r = ViewRotation::ofDegrees(deg);
    dev.setLights(r);
    const int y0 = 3, x0 = 5, th = 7, tw = 11;  // odd, not multiples of anything
    CanaryBuffer out(testContext(), static_cast<size_t>(th) * tw * g.mapFloats());
    dev.tile(y0, x0, th, tw, 10.0, 15.0, r, out.buffer()).wait();
    std::vector<float> ref(static_cast<size_t>(th) * tw * g.mapFloats());
    tileObservationMaps(d, y0, x0, th, tw, 10.0, 15.0, g, r, ref.data());
    EXPECT_TRUE(compareNear("obs_tile", out.read(), ref, kForwardTol));
    EXPECT_TRUE(out.canaryIntact("obs_tile"));
  }
  // Unrotated, a tile map is the pixel's own map.
  dev.setLights({});
  cl::Buffer one(testContext(), g.mapFloats() * sizeof(float));
  dev.tile(4, 6, 1, 1, 0, 0, {}, one).wait();
  std::vector<float> ref(g.mapFloats());
  pixelObservationMap(d, 4, 6, g, {}, ref.data());
  EXPECT_EQ(one.readAll<float>(), ref);
}

TEST(ObservationMapDevice, BadArgumentsAreErrors) {
  TestRng rng;
  const auto d = randomData(rng, 5, 5, 4);
  EXPECT_THROW(DeviceObservationMaps(testContext(), d, MapGeometry{48, 4}), clps::Error);
  DeviceObservationMaps dev(testContext(), d, MapGeometry{8, 3});
  cl::Buffer small(testContext(), 16);
  EXPECT_THROW(dev.patches({{1, 1}}, {}, small), clps::Error);
  EXPECT_THROW(dev.setLights({}, {4}), clps::Error);
}
