// Re-quantisation (clps/ps/requantisation.hpp): the parser's accepted and rejected forms; the
// export's exact values (8 bits at exposure 1 is value / 257 rounded, for every 16-bit value);
// and loading a 16-bit folder with it: the same data, bit for bit, as loading the folder's 8-bit
// export written by hand, per channel before the grey mean; the bit depth it reports; and an
// export so dark that it leaves nothing refused, naming the folder.
#include <gtest/gtest.h>

#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <string>
#include <vector>

#include "clps/ps/dataset_io.hpp"
#include "clps/ps/requantisation.hpp"
#include "support/errors.hpp"

using namespace clps::ps;
using clps::testing::expectErrorContaining;
namespace fs = std::filesystem;

namespace {

fs::path freshDir(const std::string& tag) {
  const fs::path p = fs::temp_directory_path() / ("clps-requantise-" + tag + "-" + std::to_string(getpid()));
  fs::remove_all(p);
  fs::create_directories(p);
  return p;
}

// A 9 x 7 scene of 4 lights whose channels sweep dark to bright values (and one over full scale
// after a doubled exposure), with unequal per-channel intensities, so that the grey mean and the
// division by the intensity would differ if the export were applied after them.
SceneToWrite sweepScene() {
  SceneToWrite s;
  s.width = 9;
  s.height = 7;
  const size_t px = 63, n = 4;
  for (size_t j = 0; j < n; ++j) {
    const float t = 0.2f * (j + 1);
    s.directions.insert(s.directions.end(), {t, 0.1f, std::sqrt(1 - t * t - 0.01f)});
    s.intensities.insert(s.intensities.end(), {1.0f, 0.5f + 0.25f * j, 2.0f});
  }
  s.images.resize(n * px * 3);
  for (size_t i = 0; i < s.images.size(); ++i) s.images[i] = static_cast<float>(std::fmod(0.0037 * i * i, 0.93));
  s.mask.assign(px, 1);
  s.mask[0] = 0;
  s.normals.assign(3 * px, 0.0f);
  for (size_t p = 0; p < px; ++p) s.normals[3 * p + 2] = 1;
  return s;
}

LoadOptions quietWith(const std::string& spec) {
  LoadOptions o;
  o.progress = false;
  o.keepRawImages = true;
  o.requantisation = parseRequantisation(spec);
  return o;
}

}  // namespace

TEST(Requantisation, ParsesBitsAndExposureAndNamesTheOptionForJunk) {
  EXPECT_FALSE(parseRequantisation("none").active());
  const Requantisation eight = parseRequantisation("8");
  EXPECT_EQ(eight.bits, 8);
  EXPECT_EQ(eight.exposure, 1.0);
  const Requantisation dark = parseRequantisation("8:0.3");
  EXPECT_EQ(dark.bits, 8);
  EXPECT_DOUBLE_EQ(dark.exposure, 0.3);
  EXPECT_EQ(dark.spec, "8:0.3");
  EXPECT_EQ(parseRequantisation("16:2").bits, 16);
  for (const std::string bad : {"", "12", "8bit", "x:1", ":0.5"})
    expectErrorContaining([&] { parseRequantisation(bad); }, {"--requantise '" + bad + "'", "BITS must be 8 or 16"});
  for (const std::string bad : {"8:", "8:0", "8:-1", "8:abc", "8:0.3x", "8:inf", "8:nan"})
    expectErrorContaining([&] { parseRequantisation(bad); }, {"--requantise '" + bad + "'", "EXPOSURE must be a positive number"});
}

TEST(Requantisation, EightBitsAtExposureOneIsTheValueOver257RoundedForEverySixteenBitValue) {
  const Requantisation r = parseRequantisation("8");
  for (int v = 0; v <= 65535; ++v) {
    const float in = static_cast<float>(v / 65535.0);
    const long expected = std::lround(v / 257.0);  // v / 257 is never a half: no tie to break
    ASSERT_EQ(std::lround(r.apply(in) * 255.0), expected) << v;
  }
  const Requantisation dark = parseRequantisation("8:0.25");
  EXPECT_EQ(std::lround(dark.apply(1.0f) * 255.0), 64);  // 63.75 levels
  EXPECT_EQ(dark.apply(1.0f / 255), 0.0f);  // a level of 1 at a quarter of the exposure rounds to black
  EXPECT_EQ(parseRequantisation("8:4").apply(0.5f), 1.0f);   // over full scale: clipped
  EXPECT_EQ(parseRequantisation("8:4").apply(-0.1f), 0.0f);  // a float image's negative value
  EXPECT_EQ(parseRequantisation("none").apply(0.123f), 0.123f);
}

TEST(Requantisation, LoadingEqualsLoadingTheHandWrittenExportPerChannel) {
  const fs::path tmp = freshDir("load");
  const SceneToWrite scene = sweepScene();
  writeDiligentFolder(tmp / "sixteen", scene);  // 16-bit PNGs
  for (const std::string spec : {"8", "8:0.3", "8:2", "16:0.5"}) {
    SCOPED_TRACE(spec);
    const Requantisation r = parseRequantisation(spec);
    // The export by hand: each channel of each 16-bit file as read, requantised, written at
    // `bits` bits over a copy of the folder (writePng8/16 store value x (2^bits - 1) rounded,
    // which the export's values are exactly).
    const fs::path by = tmp / ("by-hand-" + std::to_string(r.bits) + "-" + std::to_string(r.exposure));
    writeDiligentFolder(by, scene);
    for (int j = 1; j <= 4; ++j) {
      const std::string name = "00" + std::to_string(j) + ".png";
      FloatImage img = readImage(tmp / "sixteen" / name);
      for (float& v : img.data) v = r.apply(v);
      fs::remove(by / name);
      if (r.bits == 8) writePng8(by / name, img.data.data(), img.width, img.height, img.channels);
      else writePng16(by / name, img.data.data(), img.width, img.height, img.channels);
    }
    const PhotometricData simulated = loadFolder(tmp / "sixteen", quietWith(spec));
    LoadOptions plain = quietWith("none");
    const PhotometricData byHand = loadFolder(by, plain);
    EXPECT_EQ(simulated.bitDepth, r.bits);
    EXPECT_EQ(byHand.bitDepth, r.bits);
    ASSERT_EQ(simulated.images.size(), byHand.images.size());
    for (size_t i = 0; i < simulated.images.size(); ++i) {
      ASSERT_EQ(simulated.images[i], byHand.images[i]) << i;
      ASSERT_EQ(simulated.rawImages[i], byHand.rawImages[i]) << i;
    }
  }
  // Unchanged without it: the files' own 16 bits.
  EXPECT_EQ(loadFolder(tmp / "sixteen", quietWith("none")).bitDepth, 16);
  fs::remove_all(tmp);
}

TEST(Requantisation, AnExportThatLeavesEveryImageBlackIsRefusedNamingTheFolder) {
  const fs::path tmp = freshDir("black");
  SceneToWrite scene = sweepScene();
  for (float& v : scene.images) v = std::min(v, 0.01f);
  writeDiligentFolder(tmp / "dim", scene);
  expectErrorContaining([&] { loadFolder(tmp / "dim", quietWith("8:0.1")); },
                        {(tmp / "dim").string(), "--requantise 8:0.1", "black inside the mask"});
  EXPECT_NO_THROW(loadFolder(tmp / "dim", quietWith("8:1")));  // 0.01 of full scale is 3 levels at 8 bits
  fs::remove_all(tmp);
}
