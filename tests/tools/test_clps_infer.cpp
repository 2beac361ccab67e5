// clps-infer as a user runs it: a synthetic Lambertian sphere in the generic layout (16-bit PGM
// images written here), DiLiGenT's ball when present, and the bad inputs of issue 4 (exit 2, the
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

#include "support/run_tool.hpp"

using clps::testing::runTool;
namespace fs = std::filesystem;

namespace {

fs::path tempDir(const std::string& tag) {
  const fs::path p = fs::temp_directory_path() / ("clps-infer-" + tag + "-" + std::to_string(getpid()));
  fs::remove_all(p);
  fs::create_directories(p);
  return p;
}

std::string readFile(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

// Binary 16-bit PGM (big-endian samples), which OpenCV's reader accepts like PNG.
void writePgm16(const fs::path& p, int w, int h, const std::vector<double>& v) {
  std::ofstream out(p, std::ios::binary);
  out << "P5\n" << w << " " << h << "\n65535\n";
  for (double x : v) {
    const auto q = static_cast<uint16_t>(std::lround(std::clamp(x, 0.0, 1.0) * 65535));
    out.put(static_cast<char>(q >> 8)).put(static_cast<char>(q & 0xff));
  }
}

constexpr int kW = 41, kH = 37;
constexpr double kR = 15.0;

// A Lambertian sphere (albedo 0.8) under 12 lights within 35 degrees of the view axis, in the
// generic layout; every pixel whose normal is lit by all lights is inside (mask.png is written
// as a 16-bit PGM too: nonzero = inside).
fs::path writeSphere(const fs::path& dir) {
  fs::create_directories(dir);
  std::string lights;
  std::vector<std::array<double, 3>> L;
  for (int j = 0; j < 12; ++j) {
    const double tilt = (15 + 20 * (j % 2)) * M_PI / 180, az = 2 * M_PI * j / 12;
    L.push_back({std::sin(tilt) * std::cos(az), std::sin(tilt) * std::sin(az), std::cos(tilt)});
    char line[128];
    std::snprintf(line, sizeof line, "img%02d.pgm %.9f %.9f %.9f\n", j, L[j][0], L[j][1], L[j][2]);
    lights += line;
  }
  std::ofstream(dir / "lights.txt") << lights;
  std::vector<double> mask(kW * kH, 0.0);
  std::vector<std::vector<double>> images(12, std::vector<double>(kW * kH, 0.0));
  for (int r = 0; r < kH; ++r)
    for (int c = 0; c < kW; ++c) {
      const double x = (c - (kW - 1) / 2.0) / kR, y = -(r - (kH - 1) / 2.0) / kR;
      if (x * x + y * y >= 1) continue;
      const double z = std::sqrt(1 - x * x - y * y);
      bool all = true;
      for (int j = 0; j < 12; ++j) {
        const double d = x * L[j][0] + y * L[j][1] + z * L[j][2];
        all &= d > 0;
        images[j][r * kW + c] = 0.8 * std::max(0.0, d);
      }
      mask[r * kW + c] = all ? 1.0 : 0.0;
    }
  for (int j = 0; j < 12; ++j) {
    char name[32];
    std::snprintf(name, sizeof name, "img%02d.pgm", j);
    writePgm16(dir / name, kW, kH, images[j]);
  }
  writePgm16(dir / "mask.pgm", kW, kH, mask);
  fs::rename(dir / "mask.pgm", dir / "mask.png");  // the reader goes by content, not extension
  return dir;
}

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
