// The DiLiGenT development objects (../shared/data/diligent or $CLPS_DILIGENT_DIR): loading, the
// conventions (light directions against the ground-truth normals), and the classical solvers'
// accuracy against the published least-squares figures. Skipped, with a message, without the data.
#include <gtest/gtest.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>

#include "clps/ps/classical.hpp"
#include "clps/ps/dataset_io.hpp"
#include "clps/ps/evaluation.hpp"

using namespace clps::ps;
namespace fs = std::filesystem;

namespace {

fs::path diligentDir() {
  if (const char* d = std::getenv("CLPS_DILIGENT_DIR"); d && *d) return d;
  return fs::path(CLPS_SOURCE_DIR) / ".." / "shared" / "data" / "diligent";
}

// Loads one object once per test process (16-bit full-resolution PNGs take a second or two).
const PhotometricData* object(const std::string& name) {
  static std::map<std::string, PhotometricData> cache;
  const fs::path dir = diligentDir() / name;
  if (!fs::exists(dir / "filenames.txt")) return nullptr;
  auto it = cache.find(name);
  if (it == cache.end()) {
    LoadOptions o;
    o.progress = false;
    it = cache.emplace(name, loadFolder(dir, o)).first;
  }
  return &it->second;
}

#define REQUIRE_OBJECT(var, name)                                                                    \
  const PhotometricData* var = object(name);                                                         \
  if (!var) GTEST_SKIP() << "DiLiGenT object " << name << " not found under " << diligentDir()      \
                         << " (set CLPS_DILIGENT_DIR)";

double meanError(const PhotometricData& d, const std::vector<float>& normals) {
  return errorStats(angularErrorMap(normals, d.normals, d.mask)).mean;
}

}  // namespace

TEST(Diligent, BallLoadsWithItsLightsMaskAndGroundTruth) {
  REQUIRE_OBJECT(d, "ballPNG");
  EXPECT_EQ(d->width, 612);
  EXPECT_EQ(d->height, 512);
  EXPECT_EQ(d->numLights(), 96);
  EXPECT_TRUE(d->hasNormals());
  EXPECT_GT(d->maskedPixels(), 10000u);
  EXPECT_TRUE(d->warnings.empty());
  // The first light of light_directions.txt, as written there.
  EXPECT_NEAR(d->lights[0], -0.0635, 1e-3);
  EXPECT_NEAR(d->lights[1], -0.4317, 1e-3);
}

// y up: on the ball, pixels near the top rows (small row index) have ground-truth n_y > 0, and
// the pixel brightest under a light pointing up and right lies in the upper right quadrant.
TEST(Diligent, ConventionsXRightYUpHoldOnTheBall) {
  REQUIRE_OBJECT(d, "ballPNG");
  double topNy = 0, bottomNy = 0, leftNx = 0, rightNx = 0;
  long top = 0, bottom = 0, left = 0, right = 0;
  double rowSum = 0, colSum = 0, count = 0;
  for (int r = 0; r < d->height; ++r)
    for (int c = 0; c < d->width; ++c)
      if (d->inMask(r, c)) rowSum += r, colSum += c, count += 1;
  const double cr = rowSum / count, cc = colSum / count;
  for (int r = 0; r < d->height; ++r)
    for (int c = 0; c < d->width; ++c) {
      if (!d->inMask(r, c)) continue;
      const float* n = &d->normals[3 * (static_cast<size_t>(r) * d->width + c)];
      if (r < cr - 50) topNy += n[1], ++top;
      if (r > cr + 50) bottomNy += n[1], ++bottom;
      if (c < cc - 50) leftNx += n[0], ++left;
      if (c > cc + 50) rightNx += n[0], ++right;
    }
  EXPECT_GT(topNy / top, 0.3);
  EXPECT_LT(bottomNy / bottom, -0.3);
  EXPECT_LT(leftNx / left, -0.3);
  EXPECT_GT(rightNx / right, 0.3);
}

TEST(Diligent, BallLeastSquaresIsWithinHalfADegreeOfThePublished410) {
  REQUIRE_OBJECT(d, "ballPNG");
  const auto stats = errorStats(angularErrorMap(solveLeastSquares(*d), d->normals, d->mask));
  std::cout << humanLine("ballPNG lstsq", stats) << "\n";
  EXPECT_NEAR(stats.mean, 4.10, 0.5);
  EXPECT_GT(stats.under10, 0.8);
}

TEST(Diligent, RobustVariantBeatsLeastSquaresOnEveryDevelopmentObject) {
  for (const char* name : {"ballPNG", "catPNG-crop", "pot1PNG-crop"}) {
    REQUIRE_OBJECT(d, name);
    const double ls = meanError(*d, solveLeastSquares(*d));
    const double robust = meanError(*d, solveRobust(*d));
    std::cout << name << ": lstsq " << ls << " deg, robust " << robust << " deg\n";
    EXPECT_LT(robust, ls) << name;
  }
}

TEST(Diligent, CropsAreNearTheIndependentRecomputation) {
  // 8-bit crops: 8.77 (cat) and 10.08 (pot1) recomputed independently (data README).
  REQUIRE_OBJECT(cat, "catPNG-crop");
  REQUIRE_OBJECT(pot, "pot1PNG-crop");
  EXPECT_NEAR(meanError(*cat, solveLeastSquares(*cat)), 8.77, 0.5);
  EXPECT_NEAR(meanError(*pot, solveLeastSquares(*pot)), 10.08, 0.5);
}

TEST(Diligent, DroppingImagesKeepsTheRestInOrder) {
  const fs::path dir = diligentDir() / "catPNG-crop";
  if (!fs::exists(dir / "filenames.txt")) GTEST_SKIP() << "DiLiGenT catPNG-crop not found under " << diligentDir();
  REQUIRE_OBJECT(full, "catPNG-crop");
  LoadOptions o;
  o.progress = false;
  o.dropFirst = 20;
  o.dropImages = {96};
  const auto d = loadFolder(dir, o);
  ASSERT_EQ(d.numLights(), 75);
  EXPECT_EQ(d.imageFiles.front(), "021.png");
  EXPECT_EQ(d.imageFiles.back(), "095.png");
  for (int k = 0; k < 3; ++k) EXPECT_EQ(d.lights[k], full->lights[3 * 20 + k]);
  EXPECT_EQ(d.value(0, 100, 100), full->value(20, 100, 100));
  o = {};
  o.progress = false;
  o.flipNormalsY = true;
  const auto flipped = loadFolder(dir, o);
  const size_t p = 3 * (150 * static_cast<size_t>(d.width) + 150);
  EXPECT_EQ(flipped.normals[p + 1], -full->normals[p + 1]);
  EXPECT_EQ(flipped.normals[p], full->normals[p]);
}
