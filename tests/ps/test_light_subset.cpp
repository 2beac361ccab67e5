// Light subsets (clps/ps/light_subset.hpp): the parser's accepted and rejected forms, the exact
// lights each kind selects (farthest-point spread on a 3 x 3 grid and on a set with known
// distances; the first N; image numbers after dropped images), and the data they leave.
#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include "clps/ps/dataset_io.hpp"
#include "clps/ps/light_subset.hpp"
#include "support/errors.hpp"

using namespace clps::ps;
using clps::testing::expectErrorContaining;

namespace {

std::vector<float> direction(double tiltDeg, double azimuthDeg) {
  const double t = tiltDeg * M_PI / 180, a = azimuthDeg * M_PI / 180;
  return {static_cast<float>(std::sin(t) * std::cos(a)), static_cast<float>(std::sin(t) * std::sin(a)),
          static_cast<float>(std::cos(t))};
}

// `n` lights on a 1 x 1 image whose value under light j is j; raw value 10 j.
PhotometricData data(const std::vector<float>& lights) {
  PhotometricData d;
  d.width = d.height = 1;
  d.lights = lights;
  for (int j = 0; j < d.numLights(); ++j) {
    d.images.push_back(static_cast<float>(j));
    d.rawImages.push_back(10.0f * j);
    d.imageFiles.push_back("img" + std::to_string(j) + ".png");
  }
  d.mask = {1};
  d.normals = {0, 0, 1};
  d.name = "obj";
  return d;
}

std::vector<float> grid3x3() {
  std::vector<float> l;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) {
      const double x = 0.5 * (c - 1), y = 0.5 * (1 - r), z = std::sqrt(1 - x * x - y * y);
      l.insert(l.end(), {static_cast<float>(x), static_cast<float>(y), static_cast<float>(z)});
    }
  return l;
}

}  // namespace

TEST(LightSubset, ParsesEachKind) {
  EXPECT_EQ(parseLightSubset("all").kind, LightSubset::Kind::All);
  const auto even = parseLightSubset("even:10");
  EXPECT_EQ(even.kind, LightSubset::Kind::Even);
  EXPECT_EQ(even.count, 10);
  EXPECT_EQ(even.spec, "even:10");
  const auto first = parseLightSubset("first:40");
  EXPECT_EQ(first.kind, LightSubset::Kind::First);
  EXPECT_EQ(first.count, 40);
  const auto list = parseLightSubset("9,1,5");
  EXPECT_EQ(list.kind, LightSubset::Kind::List);
  EXPECT_EQ(list.numbers, (std::vector<int>{1, 5, 9}));
}

TEST(LightSubset, RejectsBadSpecsNamingTheOption) {
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"even:2", "at least 3"},        {"first:0", "at least 3"},     {"even:", "whole number"},
      {"even:ten", "whole number"},    {"even:-4", "whole number"},   {"even:4.5", "whole number"},
      {"odd:5", "unknown kind 'odd'"}, {"1,1,2", "listed twice"},     {"0,1,2", "start at 1"},
      {"1,2", "at least 3"},           {"1,,3", "'' is not"},         {"1,a,3", "'a' is not"},
      {"", "'' is not"},               {"-1,2,3", "'-1' is not"},     {" 1,2,3", "' 1' is not"},
      {"1,2,3,", "'' is not"},
  };
  for (const auto& [spec, why] : cases) {
    SCOPED_TRACE(spec);
    expectErrorContaining([&] { parseLightSubset(spec); }, {"--light-subset '" + spec + "'", why});
  }
}

TEST(LightSubset, EvenSpreadOfAThreeByThreeGridIsTheCentreAndTheCorners) {
  // First the centre (largest z), then a corner (the four tie: the lowest index), then each
  // other corner (45 degrees from the centre, 60 or 90 from a corner: the centre is the nearest
  // chosen light of all three, so they tie), the edge midpoints (30 degrees from it) last.
  EXPECT_EQ(evenlySpreadLights(grid3x3(), 5), (std::vector<int>{0, 2, 4, 6, 8}));
  EXPECT_EQ(evenlySpreadLights(grid3x3(), 3), (std::vector<int>{0, 2, 4}));
  EXPECT_EQ(evenlySpreadLights(grid3x3(), 9).size(), 9u);
}

TEST(LightSubset, EvenSpreadTakesTheFarthestLightEachTime) {
  std::vector<float> l;
  for (auto [tilt, az] : std::vector<std::pair<double, double>>{{10, 0}, {40, 0}, {38, 180}, {20, 90}, {45, 90}, {0, 0}}) {
    const auto d = direction(tilt, az);
    l.insert(l.end(), d.begin(), d.end());
  }
  // The axis (5); the largest tilt (4, 45 deg); then 1 (40 deg from the axis, 57 from 4) over 2
  // (38 deg from the axis); then 2 (78 deg from 1).
  EXPECT_EQ(evenlySpreadLights(l, 2), (std::vector<int>{4, 5}));
  EXPECT_EQ(evenlySpreadLights(l, 3), (std::vector<int>{1, 4, 5}));
  EXPECT_EQ(evenlySpreadLights(l, 4), (std::vector<int>{1, 2, 4, 5}));
}

TEST(LightSubset, ChoosesTheFirstNAndListedImagesAfterDroppedOnes) {
  PhotometricData d = data(grid3x3());
  EXPECT_EQ(chooseLights(parseLightSubset("first:4"), d), (std::vector<int>{0, 1, 2, 3}));
  EXPECT_EQ(chooseLights(parseLightSubset("even:5"), d), (std::vector<int>{0, 2, 4, 6, 8}));
  EXPECT_EQ(chooseLights(parseLightSubset("9,3,1"), d), (std::vector<int>{0, 2, 8}));  // no numbers: positions
  // As after --drop-first 3 of a 12-image folder: images 4..12 are loaded.
  d.imageNumbers = {4, 5, 6, 7, 8, 9, 10, 11, 12};
  EXPECT_EQ(chooseLights(parseLightSubset("12,4,7"), d), (std::vector<int>{0, 3, 8}));
  expectErrorContaining([&] { chooseLights(parseLightSubset("3,4,5"), d); }, {"obj", "image 3 is not loaded", "dropped"});
  expectErrorContaining([&] { chooseLights(parseLightSubset("4,5,13"), d); }, {"image 13 is not loaded"});
  expectErrorContaining([&] { chooseLights(parseLightSubset("first:10"), d); }, {"obj", "first:10 asks for 10 lights; 9 are loaded"});
  expectErrorContaining([&] { chooseLights(parseLightSubset("even:10"), d); }, {"even:10 asks for 10 lights; 9 are loaded"});
  EXPECT_THROW(chooseLights(parseLightSubset("even:10"), d), InputError);  // bad input, as a bad file
}

TEST(LightSubset, SelectedDataKeepsImagesLightsNamesAndNumbersAligned) {
  const PhotometricData d = data(grid3x3());
  const PhotometricData s = applyLightSubset(d, parseLightSubset("2,5,9"));
  ASSERT_EQ(s.numLights(), 3);
  EXPECT_EQ(s.images, (std::vector<float>{1, 4, 8}));
  EXPECT_EQ(s.rawImages, (std::vector<float>{10, 40, 80}));
  EXPECT_EQ(s.imageFiles, (std::vector<std::string>{"img1.png", "img4.png", "img8.png"}));
  EXPECT_EQ(s.imageNumbers, (std::vector<int>{2, 5, 9}));
  for (int k = 0; k < 3; ++k) EXPECT_EQ(s.lights[3 * 1 + k], d.lights[3 * 4 + k]);
  EXPECT_EQ(s.normals, d.normals);
  EXPECT_EQ(s.mask, d.mask);
  EXPECT_EQ(applyLightSubset(d, parseLightSubset("all")).images, d.images);
}
