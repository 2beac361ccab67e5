// clps-render as a user runs it: scenes in the DiLiGenT and CyclesPS layouts, the conversion
// back, the test suite with its least-squares report, and the error paths (exit status 2).
#include <gtest/gtest.h>

#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "support/run_tool.hpp"
#include "support/files.hpp"
#include "support/meshes.hpp"

using clps::testing::runTool;
namespace fs = std::filesystem;

namespace {
fs::path tempDir(const std::string& what) { return clps::testing::freshTempDir("render-tool-" + what, false); }
}  // namespace

TEST(ClpsRender, WritesADiligentFolder) {
  const fs::path out = tempDir("scene");
  auto r = runTool("clps-render", "scene " + out.string() +
                                      " --size 40 --lights 12 --seed 3 --colour --ambient 0.01 --full-well 10000"
                                      " --read-noise 0.001 --calibration-error 0.5 --min-intensity 0.5 --max-intensity 1.5");
  ASSERT_EQ(r.exitCode, 0) << r.output;
  for (const char* f : {"filenames.txt", "001.png", "012.png", "light_directions.txt", "light_intensities.txt", "mask.png",
                        "Normal_gt.mat"})
    EXPECT_TRUE(fs::exists(out / f)) << f;
  std::ifstream names(out / "filenames.txt");
  int lines = 0;
  for (std::string line; std::getline(names, line);) lines += !line.empty();
  EXPECT_EQ(lines, 12);
  // Existing output is never overwritten.
  auto again = runTool("clps-render", "scene " + out.string() + " --size 40 --lights 12");
  EXPECT_EQ(again.exitCode, 2) << again.output;
  EXPECT_NE(again.output.find("exists"), std::string::npos) << again.output;
  fs::remove_all(out);
}

TEST(ClpsRender, CyclesPsLayoutRoundTripsThroughTheConverter) {
  const fs::path root = tempDir("cycles");
  const fs::path object = root / "PRPS" / "blob";
  auto r = runTool("clps-render", "scene " + object.string() + " --size 32 --lights 9 --layout cyclesps --set metallic");
  ASSERT_EQ(r.exitCode, 0) << r.output;
  EXPECT_TRUE(fs::exists(object / "images_metallic" / "00008.tif"));
  auto c = runTool("clps-render", "from-cyclesps " + object.string() + " metallic " + (root / "dil").string());
  ASSERT_EQ(c.exitCode, 0) << c.output;
  EXPECT_TRUE(fs::exists(root / "dil" / "009.png"));
  EXPECT_TRUE(fs::exists(root / "dil" / "Normal_gt.mat"));
  fs::remove_all(root);
}

TEST(ClpsRender, SuiteWritesEveryScene) {
  const fs::path out = tempDir("suite");
  auto r = runTool("clps-render", "suite " + out.string() + " --size 24 --evaluate");
  ASSERT_EQ(r.exitCode, 0) << r.output;
  std::ifstream in(out / "suite.json");
  const auto suite = nlohmann::json::parse(in);
  ASSERT_EQ(suite["scenes"].size(), 18u);
  for (const auto& s : suite["scenes"]) EXPECT_TRUE(fs::exists(out / s["name"].get<std::string>() / "mask.png"));
  std::ifstream ls(out / "lstsq.json");
  const auto errors = nlohmann::json::parse(ls);
  ASSERT_EQ(errors.size(), 18u);
  for (const auto& e : errors) {
    EXPECT_GT(e["mean_deg"].get<double>(), 0.0);
    EXPECT_LT(e["mean_deg"].get<double>(), 60.0);
  }
  EXPECT_NE(r.out.find("sphere_specular_17"), std::string::npos) << r.out;
  fs::remove_all(out);
}

TEST(ClpsRender, BadInputExitsWithStatusTwo) {
  const fs::path out = tempDir("bad");
  auto bits = runTool("clps-render", "scene " + out.string() + " --bits 12");
  EXPECT_EQ(bits.exitCode, 2) << bits.output;
  EXPECT_NE(bits.output.find("--bits"), std::string::npos) << bits.output;
  for (const char* n : {"0", "-1"}) {
    auto count = runTool("clps-render", "scene " + out.string() + " --lights " + n);
    EXPECT_EQ(count.exitCode, 2) << count.output;
    EXPECT_NE(count.output.find("--lights must be >= 1"), std::string::npos) << count.output;
  }
  auto huge = runTool("clps-render", "scene " + out.string() + " --size 1400 --lights 3");
  EXPECT_EQ(huge.exitCode, 2) << huge.output;
  EXPECT_NE(huge.output.find("more than 65535 radiosity points"), std::string::npos) << huge.output;
  auto material = runTool("clps-render", "scene " + out.string() + " --material velvet");
  EXPECT_EQ(material.exitCode, 2);
  EXPECT_NE(material.output.find("velvet"), std::string::npos) << material.output;
  fs::create_directories(out);
  std::ofstream(out / "lights.txt") << "0 0 1\n0.5 0.5\n";
  auto lights = runTool("clps-render", "scene " + (out / "s").string() + " --light-file " + (out / "lights.txt").string());
  EXPECT_EQ(lights.exitCode, 2);
  EXPECT_NE(lights.output.find("lights.txt:2"), std::string::npos) << lights.output;
  EXPECT_FALSE(fs::exists(out / "s")) << "nothing half-written";
  auto missing = runTool("clps-render", "from-cyclesps " + (out / "nothing").string() + " specular " + (out / "x").string());
  EXPECT_EQ(missing.exitCode, 2);
  EXPECT_NE(missing.output.find("light.txt"), std::string::npos) << missing.output;
  fs::remove_all(out);
}

// The capture's options are checked as the scene's are: a NaN light radius (it rendered spheres
// without a highlight) or focal length is exit 2 naming the option, before anything is written.
TEST(ClpsRender, CaptureOptionsOutOfRangeExitTwoNamingTheOption) {
  const fs::path out = tempDir("capture-options");
  fs::remove_all(out);
  for (const auto& [args, expect] : std::vector<std::pair<std::string, std::string>>{
           {"--light-radius nan", "--light-radius: must be a number in (0, 20], got nan"},
           {"--light-radius 0", "--light-radius: must be a number in (0, 20], got 0"},
           {"--focal nan", "--focal: must be a positive number, got nan"},
           {"--sphere-radius -3", "--sphere-radius: must be a positive number, got -3"},
           {"--size 0", "--size: must be an integer from 8 to 4096, got 0"}}) {
    SCOPED_TRACE(args);
    const auto r = runTool("clps-render", "capture " + out.string() + " --size 64 --lights 3 " + args);
    EXPECT_EQ(r.exitCode, 2) << r.output;
    EXPECT_NE(r.err.find(expect), std::string::npos) << r.err;
    EXPECT_FALSE(fs::exists(out));
  }
}

TEST(ClpsRender, MeshSceneWritesAnObjectAndRefusesBadMeshesNamingThem) {
  const fs::path dir = tempDir("mesh-scene");
  fs::create_directories(dir / "meshes");
  std::ofstream(dir / "meshes" / "octahedron.obj") << clps::testing::octahedronObj();
  std::ofstream(dir / "meshes" / "README.md") << "not a mesh\n";  // ignored: not a mesh file's extension
  const fs::path out = dir / "object";
  auto r = runTool("clps-render", "mesh-scene " + out.string() + " --meshes " + (dir / "meshes").string() +
                                      " --size 32 --lights 6 --paths 2 --seed 4");
  ASSERT_EQ(r.exitCode, 0) << r.output;
  for (const char* f : {"filenames.txt", "001.png", "006.png", "light_directions.txt", "mask.png", "Normal_gt.mat"})
    EXPECT_TRUE(fs::exists(out / f)) << f;
  // Every clps tool reads it: least squares on it runs and scores against its ground truth.
  auto solve = runTool("clps-infer", out.string() + " -o " + (dir / "solved").string() + " --method lstsq");
  EXPECT_EQ(solve.exitCode, 0) << solve.output;
  EXPECT_NE(solve.output.find("mean"), std::string::npos) << solve.output;

  std::ofstream(dir / "empty.obj") << "";
  std::ofstream(dir / "nan.obj") << "v 0 0 0\nv nan 0 0\nv 0 1 0\nf 1 2 3\n";
  std::ofstream(dir / "degenerate.obj") << "v 0 0 0\nv 1 0 0\nv 2 0 0\nf 1 2 3\n";
  for (const char* bad : {"missing.obj", "empty.obj", "nan.obj", "degenerate.obj"}) {
    const fs::path target = dir / (std::string("out-") + bad);
    auto b = runTool("clps-render", "mesh-scene " + target.string() + " --meshes " + (dir / bad).string() + " --size 32");
    EXPECT_EQ(b.exitCode, 2) << bad << ": " << b.output;
    EXPECT_NE(b.err.find((dir / bad).string()), std::string::npos) << bad << ": " << b.output;
    EXPECT_FALSE(fs::exists(target)) << bad << ": nothing is written";
  }
  auto none = runTool("clps-render", "mesh-scene " + (dir / "x").string() + " --meshes " + dir.string() + "/solved --size 32");
  EXPECT_EQ(none.exitCode, 2) << none.output;
  fs::remove_all(dir);
}
