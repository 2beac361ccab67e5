// The worked example of docs/capture.md, command for command: a rendered own capture (object,
// mirror sphere, matte sphere; no light files) calibrated, its normals estimated with the
// calibrated lights, integrated into a depth map and a mesh. Checked against the capture's truth:
// the normals as good as with the true lights, the depth, the mesh read back by Python.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <iostream>
#include <nlohmann/json.hpp>

#include "support/files.hpp"
#include "support/run_tool.hpp"

using clps::testing::readFile;
using clps::testing::runTool;
namespace fs = std::filesystem;

TEST(CaptureEndToEnd, FromRenderedPhotographsToLightsNormalsDepthAndMesh) {
  const fs::path tmp = clps::testing::freshTempDir("capture-e2e");
  const std::string cap = (tmp / "capture").string();
  // docs/capture.md, "A worked example".
  auto r = runTool("clps-render", "capture " + cap + " --seed 3");
  ASSERT_EQ(r.exitCode, 0) << r.output;
  r = runTool("clps-calibrate", cap + "/chrome --matte " + cap + "/matte --object " + cap + "/object");
  ASSERT_EQ(r.exitCode, 0) << r.output;
  r = runTool("clps-infer", cap + "/object -o " + cap + "/result --depth --mesh");
  ASSERT_EQ(r.exitCode, 0) << r.output;
  std::cout << r.out;

  // The same estimate with the true lights, for comparison.
  fs::copy(cap + "/object", tmp / "object-true", fs::copy_options::recursive);
  fs::copy_file(cap + "/truth/lights.txt", tmp / "object-true" / "lights.txt", fs::copy_options::overwrite_existing);
  const auto t = runTool("clps-infer", (tmp / "object-true").string() + " -o " + (tmp / "result-true").string());
  ASSERT_EQ(t.exitCode, 0) << t.output;
  std::cout << "with the true lights: " << t.out;
  const auto calibrated = nlohmann::json::parse(readFile(cap + "/result/stats.json"))["stats"];
  const auto truth = nlohmann::json::parse(readFile(tmp / "result-true" / "stats.json"))["stats"];
  EXPECT_NEAR(calibrated["mean_deg"].get<double>(), truth["mean_deg"].get<double>(), 0.2);
  EXPECT_LT(calibrated["mean_deg"].get<double>(), 10.0);

  // Depth against the rendered height, after the unknown offset.
  std::vector<size_t> shape, shapeTrue;
  const auto z = clps::testing::readNpyF32(cap + "/result/depth.npy", shape);
  const auto zt = clps::testing::readNpyF32(cap + "/truth/depth.npy", shapeTrue);
  ASSERT_EQ(shape, shapeTrue);
  double sum = 0, se = 0;
  int n = 0;
  for (size_t p = 0; p < z.size(); ++p)
    if (!std::isnan(z[p]) && !std::isnan(zt[p])) sum += z[p] - zt[p], ++n;
  for (size_t p = 0; p < z.size(); ++p)
    if (!std::isnan(z[p]) && !std::isnan(zt[p])) se += std::pow(z[p] - zt[p] - sum / n, 2);
  const double rmse = std::sqrt(se / n);
  const auto depth = nlohmann::json::parse(readFile(cap + "/result/depth.json"));
  std::cout << "depth RMSE " << rmse << " px over " << n << " pixels (height range "
            << depth["z_range"][1].get<double>() - depth["z_range"][0].get<double>() << " px)\n";
  EXPECT_LT(rmse, 3.0);

  // The mesh, read by an independent reader: a vertex per pixel, colours from the albedo.
  const std::string line = clps::testing::readPlyWithPython(cap + "/result/mesh.ply");
  ASSERT_FALSE(line.empty());
  const auto ply = nlohmann::json::parse(line);
  EXPECT_EQ(ply["vertices"], n);
  EXPECT_EQ(ply["faces"], depth["mesh"]["faces"]);
  EXPECT_TRUE(ply["colours"].get<bool>());
  EXPECT_GT(ply["faces_agreeing"].get<double>(), 0.99);
}
