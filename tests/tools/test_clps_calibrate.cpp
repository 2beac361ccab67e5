// clps-calibrate on real files: a capture rendered by clps-render (mirror and matte spheres under
// known lights, orthographic and through a pinhole) recovered within 0.5 degrees and 2 %, and the
// bad images (no highlight, several, on the outline, too large, counts that differ, a black or
// other-sized matte image), bad paths and options: exit 2, the image, path or option named,
// nothing written.
#include <gtest/gtest.h>
#include <sys/stat.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <tuple>
#include <nlohmann/json.hpp>

#include "support/files.hpp"
#include "support/run_tool.hpp"

using clps::testing::readLightsFile;
using clps::testing::runTool;
namespace fs = std::filesystem;

namespace {

struct Errors {
  double meanDeg = 0, maxDeg = 0, maxIntensity = 0;
};

// Compares the calibrated lights.txt with the capture's truth (same order), printing each light.
Errors compareLights(const fs::path& calibrated, const fs::path& truth, bool intensities) {
  const auto c = readLightsFile(calibrated), t = readLightsFile(truth);
  EXPECT_EQ(c.names.size(), t.names.size());
  Errors e;
  for (size_t j = 0; j < std::min(c.names.size(), t.names.size()); ++j) {
    // atan2(|a x b|, a . b): exact for small angles (acos of a rounded dot product is not).
    const auto& a = c.values[j];
    const auto& b = t.values[j];
    const double x = a[1] * b[2] - a[2] * b[1], y = a[2] * b[0] - a[0] * b[2], z = a[0] * b[1] - a[1] * b[0];
    const double deg = std::atan2(std::sqrt(x * x + y * y + z * z), a[0] * b[0] + a[1] * b[1] + a[2] * b[2]) * 180 / M_PI;
    double worst = 0;
    for (int k = 3; k < 6 && intensities; ++k) worst = std::max(worst, std::fabs(c.values[j][k] / t.values[j][k] - 1));
    std::cout << "  light " << j + 1 << ": " << deg << " deg, intensity error " << 100 * worst << " %\n";
    e.meanDeg += deg / c.names.size(), e.maxDeg = std::max(e.maxDeg, deg), e.maxIntensity = std::max(e.maxIntensity, worst);
  }
  std::cout << "  mean " << e.meanDeg << " deg, max " << e.maxDeg << " deg, max intensity error " << 100 * e.maxIntensity << " %\n";
  return e;
}

fs::path renderCapture(const fs::path& dir, const std::string& extra) {
  const auto r = runTool("clps-render", "capture " + (dir / "cap").string() + " --size 200 --lights 20 --colour " + extra);
  EXPECT_EQ(r.exitCode, 0) << r.output;
  return dir / "cap";
}

// A 64 x 64 grey mirror-sphere picture: a disc of radius 25 at (32, 32) at 0.05 with bright spots.
struct Spot {
  double col, row, radius, value;
};
void writeSphere(const fs::path& p, const std::vector<Spot>& spots) {
  std::vector<double> v(64 * 64, 0.0);
  for (int r = 0; r < 64; ++r)
    for (int c = 0; c < 64; ++c) {
      if (std::hypot(c - 32, r - 32) > 25) continue;
      v[r * 64 + c] = 0.05;
      for (const auto& s : spots)
        if (std::hypot(c - s.col, r - s.row) <= s.radius) v[r * 64 + c] = s.value;
    }
  clps::testing::writePgm16(p, 64, 64, v);
}
void writeDiscMask(const fs::path& p, double radius) {
  std::vector<double> v(64 * 64, 0.0);
  for (int r = 0; r < 64; ++r)
    for (int c = 0; c < 64; ++c) v[r * 64 + c] = std::hypot(c - 32, r - 32) <= radius ? 1.0 : 0.0;
  clps::testing::writePgm16(p, 64, 64, v);
}

}  // namespace

TEST(ClpsCalibrate, OrthographicCaptureGivesDirectionsWithinHalfADegreeAndIntensitiesWithinTwoPercent) {
  const fs::path tmp = clps::testing::freshTempDir("calibrate-ortho");
  const fs::path cap = renderCapture(tmp, "--seed 5");
  const auto r = runTool("clps-calibrate", (cap / "chrome").string() + " --matte " + (cap / "matte").string() + " -o " +
                                               (tmp / "out").string());
  ASSERT_EQ(r.exitCode, 0) << r.output;
  std::cout << "orthographic, 20 lights within 50 degrees, spheres of radius 80 px:\n";
  const Errors e = compareLights(tmp / "out" / "lights.txt", cap / "truth" / "lights.txt", true);
  EXPECT_LT(e.maxDeg, 0.5);
  EXPECT_LT(e.maxIntensity, 0.02);
  const auto j = nlohmann::json::parse(clps::testing::readFile(tmp / "out" / "calibration.json"));
  ASSERT_EQ(j["lights"].size(), 20u);
  EXPECT_NEAR(j["chrome_sphere"]["radius_px"].get<double>(), 80, 0.3);
  EXPECT_LT(j["lights"][0]["uncertainty_deg"].get<double>(), 0.5);
  EXPECT_LT(j["lights"][0]["matte_residual"].get<double>(), 0.01);
  // The names are the chrome images relative to the output folder, so the file reads back there.
  EXPECT_EQ(readLightsFile(tmp / "out" / "lights.txt").names[0], "../cap/chrome/001.png");
  // Without its mask the chrome sphere is detected (it reflects a dim room), as the matte one was.
  fs::create_directories(tmp / "chrome-unmasked");
  for (const auto& entry : fs::directory_iterator(cap / "chrome"))
    if (entry.path().filename() != "mask.png") fs::copy_file(entry.path(), tmp / "chrome-unmasked" / entry.path().filename());
  const auto d = runTool("clps-calibrate", (tmp / "chrome-unmasked").string() + " -o " + (tmp / "detected").string());
  ASSERT_EQ(d.exitCode, 0) << d.output;
  std::cout << "the same, the chrome sphere detected:\n";
  EXPECT_LT(compareLights(tmp / "detected" / "lights.txt", cap / "truth" / "lights.txt", false).maxDeg, 0.5);
}

TEST(ClpsCalibrate, PerspectiveCaptureGivesDirectionsWithinHalfADegree) {
  const fs::path tmp = clps::testing::freshTempDir("calibrate-persp");
  const fs::path cap = renderCapture(tmp, "--seed 6 --focal 350");
  const auto ortho = runTool("clps-calibrate", (cap / "chrome").string() + " -o " + (tmp / "ortho").string());
  const auto r = runTool("clps-calibrate", (cap / "chrome").string() + " --matte " + (cap / "matte").string() +
                                               " --focal 350 -o " + (tmp / "out").string());
  ASSERT_EQ(r.exitCode, 0) << r.output;
  std::cout << "perspective (focal 350 px, field of view 32 degrees), spheres of 80 px:\n";
  const Errors e = compareLights(tmp / "out" / "lights.txt", cap / "truth" / "lights.txt", true);
  EXPECT_LT(e.maxDeg, 0.5);
  EXPECT_LT(e.maxIntensity, 0.02);
  // The same images read as orthographic are off by degrees: the camera model matters.
  ASSERT_EQ(ortho.exitCode, 0) << ortho.output;
  std::cout << "the same images calibrated as orthographic:\n";
  EXPECT_GT(compareLights(tmp / "ortho" / "lights.txt", cap / "truth" / "lights.txt", false).meanDeg, 2.0);
}

TEST(ClpsCalibrate, BadImagesAreErrorsNamingTheImageAndNothingIsWritten) {
  const fs::path tmp = clps::testing::freshTempDir("calibrate-bad");
  auto expectError = [&](const std::string& name, const std::vector<Spot>& spots, const std::string& what, double maskRadius = 25.5) {
    const fs::path dir = tmp / name;
    fs::create_directories(dir);
    writeSphere(dir / "a.pgm", {{36, 28, 2.5, 1.0}});
    writeSphere(dir / "b.pgm", spots);
    writeDiscMask(dir / "mask.pgm", maskRadius);
    const auto r = runTool("clps-calibrate", dir.string() + " --chrome-mask " + (dir / "mask.pgm").string() + " -o " +
                                                 (dir / "out").string());
    EXPECT_EQ(r.exitCode, 2) << r.output;
    EXPECT_NE(r.err.find((dir / "b.pgm").string()), std::string::npos) << r.err;
    EXPECT_NE(r.err.find(what), std::string::npos) << r.err;
    EXPECT_FALSE(fs::exists(dir / "out")) << name;
  };
  expectError("dark", {}, "no highlight");
  expectError("two", {{24, 30, 2, 1.0}, {40, 38, 2, 1.0}}, "2 highlights");
  expectError("outline", {{32, 45, 3, 1.0}}, "touches the sphere's outline", 46.5 - 32);
  expectError("large", {{32, 32, 9, 1.0}}, "too large to localise");

  // The good pair works, and warns about nothing.
  {
    const fs::path dir = tmp / "good";
    fs::create_directories(dir);
    writeSphere(dir / "a.pgm", {{36, 28, 2.5, 1.0}});
    writeSphere(dir / "b.pgm", {{30.5, 35, 2.5, 1.0}});
    writeDiscMask(dir / "mask.pgm", 25.5);
    const auto r = runTool("clps-calibrate", dir.string() + " --chrome-mask " + (dir / "mask.pgm").string() + " -o " + (dir / "out").string());
    EXPECT_EQ(r.exitCode, 0) << r.output;
    EXPECT_EQ(r.err.find("warning"), std::string::npos) << r.err;
    const auto l = readLightsFile(dir / "out" / "lights.txt");
    ASSERT_EQ(l.names.size(), 2u);
    // Orthographic reflection of the highlight at (36, 28) on the circle fitted to the mask.
    EXPECT_GT(l.values[0][0], 0.2);
    EXPECT_GT(l.values[0][1], 0.2);
    // Mirror images without a matte sphere: intensities 1.
    EXPECT_DOUBLE_EQ(l.values[1][3], 1.0);
    // A matte folder with another number of images than the chrome folder.
    fs::create_directories(dir / "matte");
    writeSphere(dir / "matte" / "a.pgm", {});
    const auto m = runTool("clps-calibrate", dir.string() + " --chrome-mask " + (dir / "mask.pgm").string() + " --matte " +
                                                 (dir / "matte").string() + " -o " + (dir / "out2").string());
    EXPECT_EQ(m.exitCode, 2) << m.output;
    EXPECT_NE(m.err.find("1 images, but"), std::string::npos) << m.err;
    EXPECT_FALSE(fs::exists(dir / "out2"));
  }
  // A mask that is not a disc.
  {
    const fs::path dir = tmp / "square";
    fs::create_directories(dir);
    writeSphere(dir / "a.pgm", {{36, 28, 2.5, 1.0}});
    std::vector<double> sq(64 * 64, 0.0);
    for (int r = 10; r < 54; ++r)
      for (int c = 10; c < 54; ++c) sq[r * 64 + c] = 1;
    clps::testing::writePgm16(dir / "mask.pgm", 64, 64, sq);
    const auto r = runTool("clps-calibrate", dir.string() + " --chrome-mask " + (dir / "mask.pgm").string() + " -o " + (dir / "out").string());
    EXPECT_EQ(r.exitCode, 2) << r.output;
    EXPECT_NE(r.err.find("mask.pgm: the outline is not a sphere's"), std::string::npos) << r.err;
  }
  // Usage: neither --object nor -o.
  EXPECT_EQ(runTool("clps-calibrate", (tmp / "good").string()).exitCode, 2);
}

namespace {

// The good pair of mirror-sphere images (two lights) with their mask, in `dir`.
fs::path writeGoodChrome(const fs::path& dir, const std::string& first = "a.pgm", const std::string& second = "b.pgm") {
  fs::create_directories(dir);
  writeSphere(dir / first, {{36, 28, 2.5, 1.0}});
  writeSphere(dir / second, {{30.5, 35, 2.5, 1.0}});
  writeDiscMask(dir / "mask.pgm", 25.5);
  return dir;
}
std::string chromeArgs(const fs::path& dir) { return dir.string() + " --chrome-mask " + (dir / "mask.pgm").string(); }

void expectBadInput(const clps::testing::ToolResult& r, const std::string& what) {
  EXPECT_EQ(r.exitCode, 2) << r.output;
  EXPECT_NE(r.err.find(what), std::string::npos) << "expected \"" << what << "\" in:\n" << r.err;
  EXPECT_EQ(r.err.find("internal error"), std::string::npos) << r.err;
  EXPECT_EQ(r.err.find("not in range"), std::string::npos) << "CLI11's wording, not the tool's: " << r.err;
}

}  // namespace

// Paths and options a user can get wrong: each exit 2 naming the path or option, quickly (a FIFO
// is not opened), nothing written, an existing output folder left as it was.
TEST(ClpsCalibrate, HostilePathsAndOptionsAreExitTwoAndWriteNothing) {
  const fs::path tmp = clps::testing::freshTempDir("calibrate-hostile");
  const fs::path chrome = writeGoodChrome(tmp / "chrome");
  const std::string args = chromeArgs(chrome), o = " -o " + (tmp / "out").string();
  auto calibrate = [](const std::string& a) { return runTool("clps-calibrate", a, "timeout 60 "); };
  std::ofstream(tmp / "file") << "x";
  expectBadInput(calibrate(args + " -o " + (tmp / "file" / "sub").string()), "file/sub");
  fs::create_symlink(tmp / "loop", tmp / "loop");
  expectBadInput(calibrate((tmp / "loop").string() + o), "loop");
  expectBadInput(calibrate(args + o + " --focal nan"), "--focal: must be a positive number, got nan");
  expectBadInput(calibrate(args + o + " --focal 0"), "--focal: must be a positive number, got 0");
  expectBadInput(calibrate(args + o + " --focal 100 --principal inf,0"), "--principal: must be a finite number, got inf");
  {
    const fs::path fifo = writeGoodChrome(tmp / "fifo");
    ASSERT_EQ(mkfifo((fifo / "filenames.txt").c_str(), 0600), 0);
    expectBadInput(calibrate(chromeArgs(fifo) + o), "filenames.txt: cannot read (a FIFO)");
  }
  EXPECT_FALSE(fs::exists(tmp / "out"));

  // calibration.json cannot be written (a folder of that name): lights.txt is not written either.
  fs::create_directories(tmp / "blocked" / "calibration.json");
  expectBadInput(calibrate(args + " -o " + (tmp / "blocked").string()), "calibration.json: is a folder");
  EXPECT_FALSE(fs::exists(tmp / "blocked" / "lights.txt"));

  // An object folder in DiLiGenT's layout: a lights.txt beside its light_directions.txt would leave
  // clps-infer two sets of lights.
  const fs::path diligent = tmp / "diligent";
  fs::create_directories(diligent);
  std::ofstream(diligent / "light_directions.txt") << "0 0 1\n0 0 1\n";
  writeSphere(diligent / "x.pgm", {});
  writeSphere(diligent / "y.pgm", {});
  expectBadInput(calibrate(args + " --object " + diligent.string()), "light_directions.txt: the folder holds DiLiGenT's light files");
  EXPECT_FALSE(fs::exists(diligent / "lights.txt"));
}

// Image names are bytes: names that are not UTF-8 are written to lights.txt as they are (and
// calibration.json, JSON, gets U+FFFD for the bad bytes); names lights.txt cannot hold (white
// space) are refused before anything is written.
TEST(ClpsCalibrate, NamesThatAreNotUtf8AreWrittenAndNamesWithSpacesRefused) {
  const fs::path tmp = clps::testing::freshTempDir("calibrate-names");
  const fs::path chrome = writeGoodChrome(tmp / "chrome", "a\xff.pgm", "b.pgm");
  const auto r = runTool("clps-calibrate", "'" + chrome.string() + "' --chrome-mask " + (chrome / "mask.pgm").string() + " -o " +
                                               (tmp / "out").string());
  ASSERT_EQ(r.exitCode, 0) << r.output;
  const auto lights = readLightsFile(tmp / "out" / "lights.txt");
  ASSERT_EQ(lights.names.size(), 2u);
  EXPECT_EQ(lights.names[0], "../chrome/a\xff.pgm");
  const auto j = nlohmann::json::parse(clps::testing::readFile(tmp / "out" / "calibration.json"));
  EXPECT_EQ(j["lights"][0]["chrome_image"], "a\xEF\xBF\xBD.pgm");

  const fs::path spaced = writeGoodChrome(tmp / "spaced", "a b.pgm", "c.pgm");
  const auto s = runTool("clps-calibrate", "'" + spaced.string() + "' --chrome-mask " + (spaced / "mask.pgm").string() + " -o " +
                                               (tmp / "out2").string());
  expectBadInput(s, "the image name '../spaced/a b.pgm' holds white space");
  EXPECT_FALSE(fs::exists(tmp / "out2"));
}

// A light whose intensity the matte sphere cannot give (its image black: the light off) is an
// error naming the image (it was written as intensity 0, or NaN for all), and matte images of
// another size than the chrome ones are refused, as docs/capture.md says.
TEST(ClpsCalibrate, ABlackOrOtherSizedMatteImageIsAnErrorNamingIt) {
  const fs::path tmp = clps::testing::freshTempDir("calibrate-matte");
  const fs::path chrome = writeGoodChrome(tmp / "chrome");
  auto lit = [](const fs::path& p, double value) {
    std::vector<double> v(64 * 64, 0.0);
    for (int r = 0; r < 64; ++r)
      for (int c = 0; c < 64; ++c)
        if (std::hypot(c - 32, r - 32) <= 25) v[r * 64 + c] = value;
    clps::testing::writePgm16(p, 64, 64, v);
  };
  for (const auto& [name, first, second] :
       {std::tuple<std::string, double, double>{"one-black", 0.5, 0.0}, {"all-black", 0.0, 0.0}, {"lit", 0.5, 0.4}}) {
    SCOPED_TRACE(name);
    const fs::path matte = tmp / name;
    fs::create_directories(matte);
    lit(matte / "a.pgm", first);
    lit(matte / "b.pgm", second);
    const fs::path out = tmp / ("out-" + name);
    const auto r = runTool("clps-calibrate", chromeArgs(chrome) + " --matte " + matte.string() + " --matte-mask " +
                                                 (chrome / "mask.pgm").string() + " -o " + out.string());
    if (name == "lit") {
      EXPECT_EQ(r.exitCode, 0) << r.output;
      continue;
    }
    const std::string named = (matte / (name == "one-black" ? "b.pgm" : "a.pgm")).string();
    expectBadInput(r, named + ": the matte sphere is black");
    EXPECT_FALSE(fs::exists(out));
  }
  const fs::path small = tmp / "small";
  fs::create_directories(small);
  for (const char* f : {"a.pgm", "b.pgm"}) clps::testing::writePgm16(small / f, 48, 48, std::vector<double>(48 * 48, 0.5));
  expectBadInput(runTool("clps-calibrate", chromeArgs(chrome) + " --matte " + small.string() + " -o " + (tmp / "o").string()),
                 (small / "a.pgm").string() + ": 48 x 48, but the chrome image " + (chrome / "a.pgm").string() + " is 64 x 64");
  EXPECT_FALSE(fs::exists(tmp / "o"));
}
