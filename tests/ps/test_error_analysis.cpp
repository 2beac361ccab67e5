// The error analysis (clps/ps/error_analysis.hpp) on a small object written to real files and
// read back by loadFolder: 10 x 2 grey pixels under 4 lights with chosen raw grey levels, tilts and
// angular errors (pixel p's error is p + 1 degrees), so that every bin's count, mean and median is
// known; as 8-bit and as 16-bit PNGs (the same 8-bit-equivalent levels), and the JSON and Markdown.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>

#include "clps/ps/dataset_io.hpp"
#include "clps/ps/error_analysis.hpp"
#include "clps/ps/evaluation.hpp"

using namespace clps::ps;
namespace fs = std::filesystem;

namespace {

constexpr int kW = 10, kH = 2;
// Per column: the brightest raw grey level (8-bit) and the ground-truth tilt (degrees).
constexpr int kLevel[kW] = {2, 4, 7, 9, 15, 30, 60, 120, 200, 255};
constexpr double kTilt[kW] = {5, 15, 25, 45, 62, 70, 80, 85, 10, 35};

double errorOf(int p) { return p + 1; }

// Light 0 (intensity 0.5, so its divided value is twice the raw one) and light 1 show the
// pixel's level; light 2 is black on row 0 and the level on row 1; light 3 is 1 everywhere.
// With the object's brightest 255, a light is dark below 5.1: columns 0-1 are dark in all four
// lights, the others in lights 2 and 3 (row 0) or in light 3 only (row 1).
fs::path writeObject(const fs::path& dir, int bits) {
  fs::remove_all(dir);
  fs::create_directories(dir);
  const char* lights[4] = {"0 0 1 0.5", "0.3 0 0.9539392", "0 0.3 0.9539392", "-0.3 0 0.9539392"};
  std::string list;
  for (int j = 0; j < 4; ++j) {
    std::vector<float> img(kW * kH);
    for (int r = 0; r < kH; ++r)
      for (int c = 0; c < kW; ++c) {
        const int level = j < 2 ? kLevel[c] : j == 2 ? (r == 0 ? 0 : kLevel[c]) : 1;
        img[r * kW + c] = level / 255.0f;
      }
    const std::string name = "l" + std::to_string(j) + ".png";
    if (bits == 8) writePng8(dir / name, img.data(), kW, kH, 1);
    else writePng16(dir / name, img.data(), kW, kH, 1);
    list += name + " " + lights[j] + "\n";
  }
  std::ofstream(dir / "lights.txt") << list;
  std::vector<float> normals(3 * kW * kH);
  for (int p = 0; p < kW * kH; ++p) {
    const double t = kTilt[p % kW] * M_PI / 180;
    normals[3 * p] = static_cast<float>(std::sin(t));
    normals[3 * p + 2] = static_cast<float>(std::cos(t));
  }
  writeNormalsMat(dir / "Normal_gt.mat", normals, kW, kH);
  return dir;
}

// The ground truth turned by errorOf(p) degrees about the y axis.
std::vector<float> estimate() {
  std::vector<float> n(3 * kW * kH);
  for (int p = 0; p < kW * kH; ++p) {
    const double t = (kTilt[p % kW] + errorOf(p)) * M_PI / 180;
    n[3 * p] = static_cast<float>(std::sin(t));
    n[3 * p + 2] = static_cast<float>(std::cos(t));
  }
  return n;
}

struct Expect {
  size_t pixels;
  double mean, median;
};

void expectBins(const ErrorTable& t, const std::vector<Expect>& e) {
  SCOPED_TRACE(t.key);
  ASSERT_EQ(t.bins.size(), e.size());
  for (size_t b = 0; b < e.size(); ++b) {
    SCOPED_TRACE(t.bins[b].label);
    EXPECT_EQ(t.bins[b].stats.pixels, e[b].pixels);
    EXPECT_NEAR(t.bins[b].stats.mean, e[b].mean, 1e-3);
    EXPECT_NEAR(t.bins[b].stats.median, e[b].median, 1e-3);
    EXPECT_NEAR(t.bins[b].shareOfMean, e[b].pixels * e[b].mean / (kW * kH), 1e-3);
  }
}

ErrorAnalysis analyse(int bits) {
  const fs::path dir = writeObject(fs::temp_directory_path() / ("clps-analysis-" + std::to_string(getpid())), bits);
  LoadOptions o;
  o.progress = false;
  o.keepRawImages = true;
  const PhotometricData d = loadFolder(dir, o);
  fs::remove_all(dir);
  EXPECT_EQ(d.bitDepth, bits);
  EXPECT_NEAR(d.rawImages[9] * 255, 255, 1e-3);         // light 0, before the division
  EXPECT_NEAR(d.images[9] * 255, 510, 1e-2);            // after it (intensity 0.5)
  return analyseErrors(d, angularErrorMap(estimate(), d.normals, d.mask));
}

void expectKnownTables(const ErrorAnalysis& a) {
  EXPECT_EQ(a.lights, 4);
  EXPECT_NEAR(a.objectBrightest, 255, 1e-3);
  EXPECT_NEAR(a.darkLevel, 5.1, 1e-4);
  EXPECT_EQ(a.all.pixels, static_cast<size_t>(kW * kH));
  EXPECT_NEAR(a.all.mean, 10.5, 1e-3);
  ASSERT_EQ(a.tables.size(), 4u);
  // Brightest level: columns 0-1 | 2-3 | 4 | 5 | 6 | 7-9; errors col + 1 and col + 11.
  expectBins(a.tables[0], {{4, 6.5, 6.5}, {4, 8.5, 8.5}, {2, 10, 10}, {2, 11, 11}, {2, 12, 12}, {6, 14, 14}});
  EXPECT_EQ(a.tables[0].bins[0].label, "0-5");
  EXPECT_EQ(a.tables[0].bins[5].label, "100+");
  // Deciles of 20 pixels: decile d holds column d - 1 of both rows (levels ascend with the column).
  std::vector<Expect> deciles;
  for (int d = 1; d <= 10; ++d) deciles.push_back({2, d + 5.0, d + 5.0});
  expectBins(a.tables[1], deciles);
  EXPECT_NEAR(a.tables[1].bins[0].lo, 2, 1e-3);
  EXPECT_NEAR(a.tables[1].bins[9].hi, 255, 1e-3);
  // Tilt: columns 0, 1, 8 | 2, 9 | 3 | 4, 5 | 6, 7.
  expectBins(a.tables[2], {{6, 9, 10}, {4, 11.5, 11.5}, {2, 9, 9}, {4, 10.5, 10.5}, {4, 12.5, 12.5}});
  EXPECT_EQ(a.tables[2].bins[4].label, "75-90");
  // Dark lights: none below 25%; row 1 beyond column 1 at 25%, row 0 at 50%, columns 0-1 at 100%.
  expectBins(a.tables[3], {{0, 0, 0}, {0, 0, 0}, {8, 16.5, 16.5}, {8, 6.5, 6.5}, {4, 6.5, 6.5}});
  EXPECT_EQ(a.tables[3].bins[2].label, "25-50%");
}

}  // namespace

TEST(ErrorAnalysis, EightBitObjectGivesTheKnownCountsAndMeans) {
  const ErrorAnalysis a = analyse(8);
  EXPECT_EQ(a.bitDepth, 8);
  expectKnownTables(a);
  const auto j = toJson(a);
  EXPECT_EQ(j["bit_depth"], 8);
  EXPECT_EQ(j["lights"], 4);
  EXPECT_EQ(j["native_levels_per_level8"], 1.0);
  EXPECT_NEAR(j["dark_fraction"].get<double>(), 0.02, 1e-12);
  EXPECT_EQ(j["all"]["pixels"], kW * kH);
  for (const char* t : {"brightest_level", "brightness_decile", "tilt", "dark_lights"}) {
    SCOPED_TRACE(t);
    ASSERT_TRUE(j["tables"].contains(t));
    for (const char* k : {"label", "lo", "hi", "pixels", "mean_deg", "median_deg", "share_of_mean_deg"})
      EXPECT_TRUE(j["tables"][t]["bins"][0].contains(k)) << k;
  }
  EXPECT_EQ(j["tables"]["brightest_level"]["bins"][0]["pixels"], 4);
  EXPECT_TRUE(j["tables"]["brightest_level"]["bins"][5]["hi"].is_null());  // open above
  const std::string md = toMarkdown(a, "obj, lstsq");
  EXPECT_EQ(md.rfind("### obj, lstsq\n", 0), 0u) << md;
  EXPECT_NE(md.find("| 0-5 | 4 | 20.0 | 6.50 | 6.50 | 0.0% | 1.30 |"), std::string::npos) << md;
  EXPECT_EQ(md.find("16-bit levels"), std::string::npos) << md;
}

TEST(ErrorAnalysis, SixteenBitObjectIsBinnedInEightBitEquivalentLevels) {
  const ErrorAnalysis a = analyse(16);
  EXPECT_EQ(a.bitDepth, 16);
  expectKnownTables(a);
  EXPECT_NEAR(toJson(a)["native_levels_per_level8"].get<double>(), 257, 1e-9);
  const std::string md = toMarkdown(a, "obj16");
  EXPECT_NE(md.find("| 5-10 | 1285-2570 | 4 |"), std::string::npos) << md;
}

TEST(ErrorAnalysis, NeedsTheRawImagesAndTheGroundTruth) {
  PhotometricData d;
  d.width = d.height = 1;
  d.lights = {0, 0, 1};
  d.images = {0.5f};
  d.mask = {1};
  d.normals = {0, 0, 1};
  EXPECT_THROW(analyseErrors(d, {1.0f}), clps::Error);  // no raw images
  d.rawImages = {0.5f};
  EXPECT_EQ(analyseErrors(d, {1.0f}).all.pixels, 1u);
  d.normals.clear();
  EXPECT_THROW(analyseErrors(d, {1.0f}), clps::Error);
}
