// clps-infer as a user runs it: a synthetic Lambertian sphere in the generic layout (16-bit PGM
// images written here), DiLiGenT's ball when present, and bad inputs (exit 2, the
// file and line named, nothing written to the output folder).
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <functional>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "support/files.hpp"
#include "support/run_tool.hpp"

using clps::testing::readFile;
using clps::testing::runTool;
using clps::testing::writePgm16;
namespace fs = std::filesystem;

namespace {

constexpr int kW = clps::testing::kSphereW, kH = clps::testing::kSphereH;
constexpr double kR = clps::testing::kSphereRadius;

fs::path tempDir(const std::string& tag) { return clps::testing::freshTempDir("infer-" + tag); }
fs::path writeSphere(const fs::path& dir) { return clps::testing::writeLambertianSphere(dir); }

// Replaces line `index` (0-based) of a text file.
void replaceLine(const fs::path& p, size_t index, const std::string& text) {
  std::istringstream in(readFile(p));
  std::string line, out;
  for (size_t i = 0; std::getline(in, line); ++i) out += (i == index ? text : line) + "\n";
  std::ofstream(p) << out;
}

// normal.npy written by clps-infer: float32 [H][W][3].
std::vector<float> readNpy(const fs::path& p) {
  const std::string b = readFile(p);
  EXPECT_EQ(b.compare(0, 6, "\x93NUMPY"), 0);
  const size_t len = static_cast<uint8_t>(b[8]) | (static_cast<size_t>(static_cast<uint8_t>(b[9])) << 8);
  EXPECT_NE(b.find("'shape': (" + std::to_string(kH) + ", " + std::to_string(kW) + ", 3)"), std::string::npos);
  std::vector<float> v((b.size() - 10 - len) / 4);
  std::memcpy(v.data(), b.data() + 10 + len, v.size() * 4);
  return v;
}

// Bit depth of a PNG from its IHDR chunk.
int pngBitDepth(const fs::path& p) {
  const std::string b = readFile(p);
  if (b.size() < 25 || b.compare(1, 3, "PNG") != 0) return -1;
  return static_cast<uint8_t>(b[24]);
}

fs::path diligent(const std::string& object) {
  const char* env = std::getenv("CLPS_DILIGENT_DIR");
  const fs::path root = env && *env ? fs::path(env) : fs::path(CLPS_SOURCE_DIR) / ".." / "shared" / "data" / "diligent";
  return root / object;
}

}  // namespace

TEST(ClpsInfer, SyntheticSphereGivesItsNormalsInEveryOutputFormat) {
  const fs::path tmp = tempDir("sphere");
  writeSphere(tmp / "sphere");
  const auto r = runTool("clps-infer", (tmp / "sphere").string() + " -o " + (tmp / "out").string());
  ASSERT_EQ(r.exitCode, 0) << r.output;
  EXPECT_NE(r.output.find("no ground truth"), std::string::npos) << r.output;
  EXPECT_EQ(pngBitDepth(tmp / "out" / "normal.png"), 8);
  EXPECT_EQ(pngBitDepth(tmp / "out" / "normal16.png"), 16);
  EXPECT_FALSE(fs::exists(tmp / "out" / "error.png"));
  const auto n = readNpy(tmp / "out" / "normal.npy");
  ASSERT_EQ(n.size(), static_cast<size_t>(kW * kH * 3));
  double worst = 0;
  int checked = 0;
  for (int row = 0; row < kH; ++row)
    for (int col = 0; col < kW; ++col) {
      const float* e = &n[3 * (row * kW + col)];
      if (e[0] == 0 && e[1] == 0 && e[2] == 0) continue;  // outside the mask
      const double x = (col - (kW - 1) / 2.0) / kR, y = -(row - (kH - 1) / 2.0) / kR, z = std::sqrt(1 - x * x - y * y);
      worst = std::max(worst, std::acos(std::min(1.0, x * e[0] + y * e[1] + z * e[2])) * 180 / M_PI);
      ++checked;
    }
  EXPECT_GT(checked, 300);
  EXPECT_LT(worst, 0.1) << "degrees (16-bit quantisation only)";
  // Rows run downward, y up: the pixel above the centre faces up (n_y > 0).
  EXPECT_GT(n[3 * ((kH / 2 - 8) * kW + kW / 2) + 1], 0.4f);
  fs::remove_all(tmp);
}

TEST(ClpsInfer, BallIsWithinHalfADegreeOfThePublishedLeastSquares) {
  if (!fs::exists(diligent("ballPNG") / "filenames.txt"))
    GTEST_SKIP() << "DiLiGenT ballPNG not found at " << diligent("ballPNG") << " (set CLPS_DILIGENT_DIR)";
  const fs::path tmp = tempDir("ball");
  const auto r = runTool("clps-infer", diligent("ballPNG").string() + " -o " + (tmp / "out").string() + " --method lstsq");
  ASSERT_EQ(r.exitCode, 0) << r.output;
  EXPECT_NE(r.out.find("ballPNG (lstsq): mean 4."), std::string::npos) << r.out;
  const auto j = nlohmann::json::parse(readFile(tmp / "out" / "stats.json"));
  EXPECT_NEAR(j["stats"]["mean_deg"].get<double>(), 4.10, 0.5);
  for (const char* key : {"median_deg", "under_10deg", "under_20deg", "under_30deg"}) EXPECT_TRUE(j["stats"].contains(key)) << key;
  EXPECT_EQ(pngBitDepth(tmp / "out" / "error.png"), 8);
  fs::remove_all(tmp);
}

TEST(ClpsInfer, RobustMethodRuns) {
  const fs::path tmp = tempDir("robust");
  writeSphere(tmp / "sphere");
  const auto r = runTool("clps-infer", (tmp / "sphere").string() + " -o " + (tmp / "out").string() + " --method robust");
  EXPECT_EQ(r.exitCode, 0) << r.output;
  EXPECT_NE(r.output.find("method robust"), std::string::npos) << r.output;
  fs::remove_all(tmp);
}

// Each bad input: exit 2, the message names the file (and line), and the output folder keeps
// what it had before (a stale normal.png stays as it was; nothing new appears).
TEST(ClpsInfer, BadInputsExitTwoNamingTheFileAndWriteNothing) {
  const fs::path tmp = tempDir("bad");
  struct Case {
    std::string name, expect;
    std::function<void(const fs::path&)> spoil;
  };
  const std::vector<Case> cases = {
      {"nan-light", "lights.txt:3", [](const fs::path& d) { replaceLine(d / "lights.txt", 2, "img02.pgm 0 nan 1"); }},
      {"missing-image", "img05.pgm", [](const fs::path& d) { fs::remove(d / "img05.pgm"); }},
      {"zero-intensity", "lights.txt:1", [](const fs::path& d) {
         std::string s = readFile(d / "lights.txt");
         s.insert(s.find('\n'), " 0");
         std::ofstream(d / "lights.txt") << s;
       }},
      {"size", "img03.pgm", [](const fs::path& d) { writePgm16(d / "img03.pgm", 5, 5, std::vector<double>(25, 0.5)); }},
      {"empty-mask", "mask.png", [](const fs::path& d) { writePgm16(d / "mask.png", kW, kH, std::vector<double>(kW * kH, 0.0)); }},
      {"mask-size", "mask.png", [](const fs::path& d) { writePgm16(d / "mask.png", kW + 1, kH, std::vector<double>((kW + 1) * kH, 1.0)); }},
      {"no-lights", "lights.txt", [](const fs::path& d) { fs::remove(d / "lights.txt"); }},
  };
  for (const auto& c : cases) {
    SCOPED_TRACE(c.name);
    const fs::path in = writeSphere(tmp / c.name), out = tmp / (c.name + "-out");
    c.spoil(in);
    fs::create_directories(out);
    std::ofstream(out / "normal.png") << "stale";
    const auto r = runTool("clps-infer", in.string() + " -o " + out.string());
    EXPECT_EQ(r.exitCode, 2) << r.output;
    EXPECT_NE(r.err.find(c.expect), std::string::npos) << r.output;
    EXPECT_EQ(readFile(out / "normal.png"), "stale");
    size_t files = 0;
    for (const auto& e : fs::directory_iterator(out)) files += e.path().filename() != "normal.png";
    EXPECT_EQ(files, 0u) << "files written to the output folder";
  }
  const auto missing = runTool("clps-infer", (tmp / "no-such-folder").string() + " -o " + (tmp / "o").string());
  EXPECT_EQ(missing.exitCode, 2);
  EXPECT_NE(missing.err.find("no-such-folder"), std::string::npos) << missing.output;
  writeSphere(tmp / "ok");
  const auto method = runTool("clps-infer", (tmp / "ok").string() + " -o " + (tmp / "o").string() + " --method nope");
  EXPECT_EQ(method.exitCode, 2);
  EXPECT_NE(method.err.find("unknown method 'nope'"), std::string::npos) << method.output;
  EXPECT_FALSE(fs::exists(tmp / "o"));
  const auto usage = runTool("clps-infer", "");
  EXPECT_NE(usage.exitCode, 0);
  EXPECT_NE(usage.output.find("Usage"), std::string::npos) << usage.output;
  fs::remove_all(tmp);
}

TEST(ClpsInfer, NonUnitLightIsNormalisedWithAWarning) {
  const fs::path tmp = tempDir("unit");
  const fs::path in = writeSphere(tmp / "in");
  replaceLine(in / "lights.txt", 0, "img00.pgm 0.5 0 1.7320508");  // length 1.80: not unit
  const auto r = runTool("clps-infer", in.string() + " -o " + (tmp / "out").string());
  EXPECT_EQ(r.exitCode, 0) << r.output;
  EXPECT_NE(r.err.find("lights.txt:1: warning"), std::string::npos) << r.output;
  fs::remove_all(tmp);
}

// Integration of a mask of one pixel (no 4-connected neighbour, no equation): a depth of 0 and a
// mesh of one vertex (it segfaulted).
TEST(ClpsInfer, DepthAndMeshOfAOnePixelMask) {
  const fs::path tmp = tempDir("one-pixel");
  const fs::path in = writeSphere(tmp / "sphere");
  std::vector<double> mask(kW * kH, 0.0);
  mask[(kH / 2) * kW + kW / 2] = 1;
  writePgm16(tmp / "mask.pgm", kW, kH, mask);
  fs::remove(in / "mask.png");
  fs::copy_file(tmp / "mask.pgm", in / "mask.png");  // OpenCV reads the PGM by its content
  const auto r = runTool("clps-infer", in.string() + " -o " + (tmp / "out").string() + " --depth --mesh");
  ASSERT_EQ(r.exitCode, 0) << r.output;
  const auto j = nlohmann::json::parse(readFile(tmp / "out" / "depth.json"));
  EXPECT_EQ(j["pixels"], 1);
  EXPECT_EQ(j["mesh"]["vertices"], 1);
  EXPECT_EQ(j["mesh"]["faces"], 0);
  fs::remove_all(tmp);
}

// A generic-layout object with a filenames.txt (the order clps-calibrate --object gives its
// lights.txt) is read with lights.txt's lights; it was read as a DiLiGenT folder, which it is
// not. A folder with both layouts' light files is refused, naming both.
TEST(ClpsInfer, AGenericObjectWithFilenamesTxtIsReadWithItsLightsFile) {
  const fs::path tmp = tempDir("calibrated");
  const fs::path in = writeSphere(tmp / "sphere");
  std::string names;
  for (const auto& n : clps::testing::readLightsFile(in / "lights.txt").names) names += n + "\n";
  std::ofstream(in / "filenames.txt") << names;
  const auto r = runTool("clps-infer", in.string() + " -o " + (tmp / "out").string());
  ASSERT_EQ(r.exitCode, 0) << r.output;
  EXPECT_TRUE(fs::exists(tmp / "out" / "normal.npy"));
  std::ofstream(in / "light_directions.txt") << "0 0 1\n";
  const auto both = runTool("clps-infer", in.string() + " -o " + (tmp / "out2").string());
  EXPECT_EQ(both.exitCode, 2) << both.output;
  EXPECT_NE(both.err.find("holds both lights.txt (the generic layout) and light_directions.txt"), std::string::npos) << both.err;
  EXPECT_FALSE(fs::exists(tmp / "out2"));
  fs::remove_all(tmp);
}

// --depth --mesh: every output is written in one step with the normals. When one cannot be
// (mesh.ply is a folder), the earlier run's normals and depth stay as they were.
TEST(ClpsInfer, AnOutputThatCannotBeWrittenLeavesTheEarlierRunsFiles) {
  const fs::path tmp = tempDir("atomic");
  const fs::path in = writeSphere(tmp / "sphere"), out = tmp / "out";
  ASSERT_EQ(runTool("clps-infer", in.string() + " -o " + out.string() + " --depth --mesh").exitCode, 0);
  const std::string normals = readFile(out / "normal.npy"), depth = readFile(out / "depth.npy");
  fs::remove(out / "mesh.ply");
  fs::create_directory(out / "mesh.ply");
  const auto r = runTool("clps-infer", in.string() + " -o " + out.string() + " --depth --mesh -m robust --integration poisson");
  EXPECT_EQ(r.exitCode, 2) << r.output;
  EXPECT_NE(r.err.find("mesh.ply: is a folder"), std::string::npos) << r.err;
  EXPECT_EQ(readFile(out / "normal.npy"), normals);
  EXPECT_EQ(readFile(out / "depth.npy"), depth);
  fs::remove_all(tmp);
}
