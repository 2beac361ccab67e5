// clps-integrate on real files: a normal map (.npy written here) of two components, one with a
// hole, on a non-square image, integrated into depth.npy / depth16.png / mesh.ply, the mesh read
// back by an independent Python reader; components of one pixel; and its bad inputs and options
// (exit 2 naming them, nothing written or replaced).
#include <gtest/gtest.h>
#include <sys/stat.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <nlohmann/json.hpp>

#include "support/files.hpp"
#include "support/run_tool.hpp"

using clps::testing::runTool;
namespace fs = std::filesystem;

namespace {

constexpr int kW = 57, kH = 41;

// A sphere cap (radius 30, centre at column 16) and a tilted plane disc with a hole (centre at
// column 42): normals, mask and the true height (orthographic, x = col - (W-1)/2, y = (H-1)/2 - row).
struct Field {
  std::vector<float> normals = std::vector<float>(3 * kW * kH, 0.0f);
  std::vector<double> z = std::vector<double>(kW * kH, NAN);
  std::vector<int> part = std::vector<int>(kW * kH, -1);
};
Field makeField() {
  Field f;
  for (int r = 0; r < kH; ++r)
    for (int c = 0; c < kW; ++c) {
      const size_t p = static_cast<size_t>(r) * kW + c;
      const double x = c - 0.5 * (kW - 1), y = 0.5 * (kH - 1) - r;
      double zx, zy;
      if (std::hypot(c - 16, r - 20) < 13) {
        const double u = c - 16, v = 20 - r;
        f.z[p] = std::sqrt(900 - u * u - v * v), zx = -u / f.z[p], zy = -v / f.z[p], f.part[p] = 0;
      } else if (const double d = std::hypot(c - 42, r - 20); d < 13 && d > 3) {
        zx = 0.4, zy = -0.25, f.z[p] = 5 + zx * x + zy * y, f.part[p] = 1;
      } else {
        continue;
      }
      const double len = std::sqrt(zx * zx + zy * zy + 1);
      f.normals[3 * p] = static_cast<float>(-zx / len), f.normals[3 * p + 1] = static_cast<float>(-zy / len);
      f.normals[3 * p + 2] = static_cast<float>(1 / len);
    }
  return f;
}

}  // namespace

TEST(ClpsIntegrate, NormalMapOfTwoComponentsWithAHoleGivesDepthPngAndAMeshThatReadsBack) {
  const fs::path tmp = clps::testing::freshTempDir("integrate");
  const Field f = makeField();
  clps::testing::writeNpyF32(tmp / "normals.npy", {kH, kW, 3}, f.normals);
  for (const std::string method : {"poisson", "bilateral"}) {
    const fs::path out = tmp / method;
    const auto r = runTool("clps-integrate", (tmp / "normals.npy").string() + " -o " + out.string() + " --integration " + method);
    ASSERT_EQ(r.exitCode, 0) << r.output;
    std::vector<size_t> shape;
    const auto z = clps::testing::readNpyF32(out / "depth.npy", shape);
    ASSERT_EQ(shape, (std::vector<size_t>{kH, kW}));
    // Per component: RMSE after its own offset.
    double sum[2] = {}, se = 0;
    int n[2] = {}, pixels = 0;
    for (size_t p = 0; p < z.size(); ++p) {
      EXPECT_EQ(std::isnan(z[p]), f.part[p] < 0) << p;
      if (f.part[p] >= 0) sum[f.part[p]] += z[p] - f.z[p], ++n[f.part[p]];
    }
    for (size_t p = 0; p < z.size(); ++p)
      if (f.part[p] >= 0) se += std::pow(z[p] - f.z[p] - sum[f.part[p]] / n[f.part[p]], 2), ++pixels;
    const double rmse = std::sqrt(se / pixels);
    std::cout << method << ": RMSE " << rmse << " px over " << pixels << " pixels\n";
    EXPECT_LT(rmse, 0.1);
    const auto j = nlohmann::json::parse(clps::testing::readFile(out / "depth.json"));
    EXPECT_EQ(j["components"], 2);
    EXPECT_EQ(j["pixels"], pixels);
    // depth16.png: 16-bit, and its recorded scale maps levels back to z.
    const std::string png = clps::testing::readFile(out / "depth16.png");
    ASSERT_GT(png.size(), 25u);
    EXPECT_EQ(static_cast<uint8_t>(png[24]), 16);
    EXPECT_GT(j["depth16_png"]["scale"].get<double>(), 0);
    EXPECT_TRUE(fs::exists(out / "depth_shaded.png"));
    // The mesh: one vertex per pixel, two faces per 2 x 2 block inside, read by Python.
    int blocks = 0;
    for (int row = 0; row + 1 < kH; ++row)
      for (int c = 0; c + 1 < kW; ++c)
        blocks += f.part[row * kW + c] >= 0 && f.part[row * kW + c + 1] >= 0 && f.part[(row + 1) * kW + c] >= 0 &&
                  f.part[(row + 1) * kW + c + 1] >= 0;
    const std::string line = clps::testing::readPlyWithPython(out / "mesh.ply");
    ASSERT_FALSE(line.empty()) << "python3 could not read " << (out / "mesh.ply");
    const auto ply = nlohmann::json::parse(line);
    EXPECT_EQ(ply["vertices"], pixels);
    EXPECT_EQ(ply["faces"], 2 * blocks);
    EXPECT_EQ(ply["faces"], j["mesh"]["faces"]);
    EXPECT_FALSE(ply["colours"].get<bool>());
    EXPECT_EQ(ply["faces_agreeing"], 1.0);  // counter-clockwise seen from the camera, like the normals
  }
}

TEST(ClpsIntegrate, BadInputsAreExitTwoAndWriteNothing) {
  const fs::path tmp = clps::testing::freshTempDir("integrate-bad");
  const Field f = makeField();
  clps::testing::writeNpyF32(tmp / "normals.npy", {kH, kW, 3}, f.normals);
  clps::testing::writeNpyF32(tmp / "flat.npy", {kH, kW}, std::vector<float>(kW * kH, 1.0f));
  auto expect2 = [&](const std::string& args, const std::string& what) {
    const auto r = runTool("clps-integrate", args + " -o " + (tmp / "out").string());
    EXPECT_EQ(r.exitCode, 2) << r.output;
    EXPECT_NE(r.err.find(what), std::string::npos) << r.err;
    EXPECT_FALSE(fs::exists(tmp / "out"));
  };
  expect2((tmp / "missing.npy").string(), "missing.npy");
  expect2((tmp / "flat.npy").string(), "flat.npy: expected a [height][width][3] array");
  expect2((tmp / "normals.npy").string() + " --integration fft", "unknown integration method 'fft'");
  expect2((tmp / "normals.npy").string() + " --principal 3,4", "--principal needs --focal");
  expect2((tmp / "normals.npy").string() + " --mask " + (tmp / "missing.png").string(), "missing.png");
}

// A mask whose components are single pixels has no 4-connected neighbours, so no equation: each
// pixel is its own component at height 0 (before, the empty system was filled and segfaulted).
TEST(ClpsIntegrate, ComponentsOfOnePixelIntegrateToZeroHeight) {
  const fs::path tmp = clps::testing::freshTempDir("integrate-one-pixel");
  std::vector<float> one(3 * kW * kH, 0.0f), isolated(3 * kW * kH, 0.0f);
  one[3 * (20 * kW + 30) + 2] = 1;
  int pixels = 0;
  for (int r = 1; r < kH; r += 2)
    for (int c = 1; c < kW; c += 2) isolated[3 * (r * kW + c) + 2] = 1, ++pixels;  // no two 4-connected
  clps::testing::writeNpyF32(tmp / "one.npy", {kH, kW, 3}, one);
  clps::testing::writeNpyF32(tmp / "isolated.npy", {kH, kW, 3}, isolated);
  for (const auto& [name, count] : {std::pair<std::string, int>{"one", 1}, {"isolated", pixels}}) {
    for (const std::string method : {"poisson", "bilateral"}) {
      SCOPED_TRACE(name + " " + method);
      const fs::path out = tmp / (name + "-" + method);
      const auto r = runTool("clps-integrate", (tmp / (name + ".npy")).string() + " -o " + out.string() + " --integration " + method);
      ASSERT_EQ(r.exitCode, 0) << r.output;
      const auto j = nlohmann::json::parse(clps::testing::readFile(out / "depth.json"));
      EXPECT_EQ(j["components"], count);
      EXPECT_EQ(j["mesh"]["vertices"], count);
      EXPECT_EQ(j["mesh"]["faces"], 0);
      std::vector<size_t> shape;
      int finite = 0;
      for (const float z : clps::testing::readNpyF32(out / "depth.npy", shape))
        if (!std::isnan(z)) {
          EXPECT_EQ(z, 0.0f);
          ++finite;
        }
      EXPECT_EQ(finite, count);
    }
  }
}

// Hostile inputs and options: each exit 2 naming the file or option, quickly (a FIFO is not
// opened), nothing written; upper-case extensions read as their lower-case selves.
TEST(ClpsIntegrate, HostileFilesAndOptionsAreExitTwoNamingThem) {
  const fs::path tmp = clps::testing::freshTempDir("integrate-hostile");
  const Field f = makeField();
  clps::testing::writeNpyF32(tmp / "normals.npy", {kH, kW, 3}, f.normals);
  auto expect2 = [&](const std::string& args, const std::string& what) {
    SCOPED_TRACE(args);
    const auto r = runTool("clps-integrate", args, "timeout 60 ");
    EXPECT_EQ(r.exitCode, 2) << r.output;
    EXPECT_NE(r.err.find(what), std::string::npos) << r.err;
    EXPECT_EQ(r.err.find("internal error"), std::string::npos) << r.err;
    EXPECT_FALSE(fs::exists(tmp / "out"));
  };
  const std::string normals = (tmp / "normals.npy").string(), o = " -o " + (tmp / "out").string();
  expect2(normals + " -o ''", "empty path");
  ASSERT_EQ(mkfifo((tmp / "fifo.npy").c_str(), 0600), 0);
  expect2((tmp / "fifo.npy").string() + o, "fifo.npy: cannot read (a FIFO)");
  expect2(normals + o + " --focal 100 --principal inf,0", "--principal: must be a finite number, got inf");
  expect2(normals + o + " --shaded-yaw nan", "--shaded-yaw: must be a finite number, got nan");
  expect2(normals + o + " --focal nan", "--focal: must be a positive number, got nan");
  expect2(normals + o + " --focal 0", "--focal: must be a positive number, got 0");
  expect2(normals + o + " --bilateral-k -1", "--bilateral-k: must be a positive number, got -1");
  // A header whose shape overflows the size (2^62 rows): refused from the header, naming the file.
  {
    std::string header = "{'descr': '<f4', 'fortran_order': False, 'shape': (4611686018427387904, 4, 3), }";
    header.append(64 - (10 + header.size() + 1) % 64, ' ');
    header += '\n';
    std::ofstream(tmp / "huge.npy", std::ios::binary)
        << std::string("\x93NUMPY\x01\x00", 8) << static_cast<char>(header.size() & 0xff) << static_cast<char>(header.size() >> 8)
        << header << std::string(48, '\0');
  }
  expect2((tmp / "huge.npy").string() + o, "huge.npy: bad dimension '4611686018427387904'");
  // Upper-case extensions: a .NPY is a .npy (it was decoded as a picture).
  fs::copy_file(tmp / "normals.npy", tmp / "upper.NPY");
  const auto r = runTool("clps-integrate", (tmp / "upper.NPY").string() + " -o " + (tmp / "upper").string());
  EXPECT_EQ(r.exitCode, 0) << r.output;
  EXPECT_TRUE(fs::exists(tmp / "upper" / "mesh.ply"));
}

// The outputs are written in one step: when one cannot be (mesh.ply is a folder), the earlier
// run's files are left as they were, not a mix of the two runs.
TEST(ClpsIntegrate, AnOutputThatCannotBeWrittenLeavesTheFolderAsItWas) {
  const fs::path tmp = clps::testing::freshTempDir("integrate-atomic");
  const Field f = makeField();
  clps::testing::writeNpyF32(tmp / "normals.npy", {kH, kW, 3}, f.normals);
  const fs::path out = tmp / "out";
  ASSERT_EQ(runTool("clps-integrate", (tmp / "normals.npy").string() + " -o " + out.string() + " --integration poisson").exitCode, 0);
  fs::remove(out / "mesh.ply");
  fs::create_directory(out / "mesh.ply");
  const std::string depth = clps::testing::readFile(out / "depth.npy"), record = clps::testing::readFile(out / "depth.json");
  const auto r = runTool("clps-integrate", (tmp / "normals.npy").string() + " -o " + out.string() + " --integration bilateral");
  EXPECT_EQ(r.exitCode, 2) << r.output;
  EXPECT_NE(r.err.find("mesh.ply: is a folder"), std::string::npos) << r.err;
  EXPECT_EQ(clps::testing::readFile(out / "depth.npy"), depth);
  EXPECT_EQ(clps::testing::readFile(out / "depth.json"), record);
  for (const auto& e : fs::directory_iterator(out)) EXPECT_NE(e.path().filename().string().rfind(".tmp-", 0), 0u) << e.path();
}
