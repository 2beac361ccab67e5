// clps-infer and clps-eval --light-subset and --analysis as a user runs them: on a rendered 8-bit
// scene (clps-render), a subset gives the same normals as a folder holding only those images,
// whichever way it is written (even:N or its image numbers); stats.json, eval.json and
// analysis.json record it; bad subsets and --analysis without ground truth exit 2 writing nothing;
// on DiLiGenT's crops (when present) the subset follows bear's protocol (drop first, then subset).
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "support/files.hpp"
#include "support/run_tool.hpp"

using clps::testing::readFile;
using clps::testing::runTool;
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

fs::path tempDir(const std::string& tag) { return clps::testing::freshTempDir("subset-" + tag); }

std::vector<std::string> lines(const fs::path& p) {
  std::istringstream in(readFile(p));
  std::vector<std::string> out;
  for (std::string l; std::getline(in, l);)
    if (!l.empty()) out.push_back(l);
  return out;
}

// A 40 x 40 scene of 12 lights in the DiLiGenT layout (quantised to 8 bits, in 16-bit PNGs), with
// ground truth.
fs::path renderScene(const fs::path& dir) {
  const auto r = runTool("clps-render", "scene " + dir.string() + " --size 40 --lights 12 --seed 7 --bits 8");
  EXPECT_EQ(r.exitCode, 0) << r.output;
  return dir;
}

// A copy of a DiLiGenT-layout folder holding only the images `numbers` (1-based): its text files'
// lines, and links to the images, the mask and the ground truth.
fs::path writeOnly(const fs::path& from, const fs::path& to, const std::vector<int>& numbers) {
  fs::create_directories(to);
  for (const char* f : {"filenames.txt", "light_directions.txt", "light_intensities.txt"}) {
    const auto all = lines(from / f);
    std::ofstream out(to / f);
    for (int n : numbers) out << all.at(n - 1) << "\n";
  }
  for (const auto& name : lines(from / "filenames.txt")) fs::create_symlink(fs::absolute(from / name), to / name);
  for (const char* f : {"mask.png", "Normal_gt.mat"}) fs::create_symlink(fs::absolute(from / f), to / f);
  return to;
}

json readJson(const fs::path& p) { return json::parse(readFile(p)); }

// Pixels over a table's bins, to check that every scored pixel is in exactly one.
size_t binnedPixels(const json& analysis, const std::string& table) {
  size_t n = 0;
  for (const auto& b : analysis["tables"][table]["bins"]) n += b["pixels"].get<size_t>();
  return n;
}

fs::path diligentRoot() {
  const char* env = std::getenv("CLPS_DILIGENT_DIR");
  return env && *env ? fs::path(env) : fs::path(CLPS_SOURCE_DIR) / ".." / "shared" / "data" / "diligent";
}

}  // namespace

TEST(LightSubsetTool, InferOnASubsetEqualsInferOnAFolderOfOnlyThoseImages) {
  const fs::path tmp = tempDir("infer");
  const fs::path scene = renderScene(tmp / "scene");
  const auto r = runTool("clps-infer", scene.string() + " -o " + (tmp / "even").string() + " --light-subset even:6 --analysis");
  ASSERT_EQ(r.exitCode, 0) << r.output;
  EXPECT_NE(r.err.find("light subset even:6: images "), std::string::npos) << r.output;
  const json stats = readJson(tmp / "even" / "stats.json");
  EXPECT_EQ(stats["light_subset"], "even:6");
  EXPECT_EQ(stats["images"], 6);
  const auto numbers = stats["image_numbers"].get<std::vector<int>>();
  ASSERT_EQ(numbers.size(), 6u);
  EXPECT_TRUE(std::is_sorted(numbers.begin(), numbers.end()));

  // The same images as a list, and as a folder of only them: the same normals, bit for bit.
  std::string list;
  for (int n : numbers) list += (list.empty() ? "" : ",") + std::to_string(n);
  const auto byList = runTool("clps-infer", scene.string() + " -o " + (tmp / "list").string() + " --light-subset " + list);
  ASSERT_EQ(byList.exitCode, 0) << byList.output;
  const fs::path only = writeOnly(scene, tmp / "only", numbers);
  const auto byFolder = runTool("clps-infer", only.string() + " -o " + (tmp / "folder").string());
  ASSERT_EQ(byFolder.exitCode, 0) << byFolder.output;
  EXPECT_EQ(readFile(tmp / "even" / "normal.npy"), readFile(tmp / "folder" / "normal.npy"));
  EXPECT_EQ(readFile(tmp / "list" / "normal.npy"), readFile(tmp / "folder" / "normal.npy"));
  EXPECT_EQ(stats["stats"], readJson(tmp / "folder" / "stats.json")["stats"]);
  EXPECT_EQ(readJson(tmp / "folder" / "stats.json")["light_subset"], "all");

  // analysis.json: the run's description, and every scored pixel in one bin of each table.
  const json a = readJson(tmp / "even" / "analysis.json");
  EXPECT_EQ(a["object"], "scene");
  EXPECT_EQ(a["light_subset"], "even:6");
  EXPECT_EQ(a["image_numbers"], stats["image_numbers"]);
  EXPECT_EQ(a["analysis"]["bit_depth"], 16);
  EXPECT_EQ(a["analysis"]["lights"], 6);
  const size_t pixels = stats["stats"]["pixels"];
  EXPECT_EQ(a["analysis"]["all"]["pixels"], pixels);
  for (const char* t : {"brightest_level", "brightness_decile", "tilt", "dark_lights"}) EXPECT_EQ(binnedPixels(a["analysis"], t), pixels) << t;
  EXPECT_EQ(readFile(tmp / "even" / "analysis.md").rfind("### scene, lstsq, lights even:6\n", 0), 0u);
  EXPECT_NE(r.out.find("| brightest grey level over the lights (levels) |"), std::string::npos) << r.out;
  fs::remove_all(tmp);
}

TEST(LightSubsetTool, BadSubsetsAndAnalysisWithoutGroundTruthExitTwoWritingNothing) {
  const fs::path tmp = tempDir("bad");
  const fs::path sphere = clps::testing::writeLambertianSphere(tmp / "sphere");  // 12 lights, no ground truth
  const fs::path scene = renderScene(tmp / "scene");
  const std::vector<std::pair<std::string, std::string>> cases = {
      {sphere.string() + " --light-subset even:2", "--light-subset 'even:2': at least 3 lights"},
      {sphere.string() + " --light-subset even:13", "even:13 asks for 13 lights; 12 are loaded"},
      {sphere.string() + " --light-subset first:13", "first:13 asks for 13 lights; 12 are loaded"},
      {sphere.string() + " --light-subset 1,1,3", "image 1 is listed twice"},
      {sphere.string() + " --light-subset 0,1,2", "image numbers start at 1"},
      {sphere.string() + " --light-subset junk", "'junk' is not an image number"},
      {sphere.string() + " --light-subset 1,2,13", "image 13 is not loaded"},
      {sphere.string() + " --drop 2 --light-subset 1,2,3", "image 2 is not loaded"},
      {sphere.string() + " --analysis", "--analysis needs the ground truth (Normal_gt.mat)"},
      {scene.string() + " --analysis --no-gt", "--analysis needs the ground truth; it cannot go with --no-gt"},
  };
  for (const auto& [args, message] : cases) {
    SCOPED_TRACE(args);
    const auto r = runTool("clps-infer", args + " -o " + (tmp / "out").string());
    EXPECT_EQ(r.exitCode, 2) << r.output;
    EXPECT_NE(r.err.find(message), std::string::npos) << r.output;
    EXPECT_FALSE(fs::exists(tmp / "out"));
  }
  const auto eval = runTool("clps-eval", tmp.string() + " --light-subset even:1");
  EXPECT_EQ(eval.exitCode, 2) << eval.output;
  EXPECT_NE(eval.err.find("--light-subset 'even:1'"), std::string::npos) << eval.output;
  fs::remove_all(tmp);
}

TEST(LightSubsetTool, EvalRecordsTheSubsetAndWritesEachObjectsAnalysis) {
  const fs::path tmp = tempDir("eval");
  renderScene(tmp / "root" / "scene");
  const auto r = runTool("clps-eval", (tmp / "root").string() + " -o " + (tmp / "out").string() +
                                          " --light-subset first:8 --analysis");
  ASSERT_EQ(r.exitCode, 0) << r.output;
  EXPECT_NE(r.out.find("all images; lights first:8"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("### scene, lstsq, lights first:8"), std::string::npos) << r.out;
  const json j = readJson(tmp / "out" / "eval.json");
  EXPECT_EQ(j["light_subset"], "first:8");
  EXPECT_EQ(j["objects"][0]["images"], 8);
  EXPECT_EQ(j["objects"][0]["image_numbers"], (std::vector<int>{1, 2, 3, 4, 5, 6, 7, 8}));
  const json a = readJson(tmp / "out" / "scene" / "analysis.json");
  EXPECT_EQ(a["analysis"]["lights"], 8);
  EXPECT_EQ(a["analysis"]["all"]["pixels"], j["objects"][0]["pixels"]);
  EXPECT_EQ(a["protocol"], "all images; lights first:8");
  EXPECT_TRUE(fs::exists(tmp / "out" / "scene" / "analysis.md"));
  // The same images by clps-infer: the same error.
  const auto one = runTool("clps-infer", (tmp / "root" / "scene").string() + " -o " + (tmp / "one").string() +
                                             " --light-subset 1,2,3,4,5,6,7,8");
  ASSERT_EQ(one.exitCode, 0) << one.output;
  EXPECT_NEAR(readJson(tmp / "one" / "stats.json")["stats"]["mean_deg"].get<double>(),
              j["objects"][0]["mean_deg"].get<double>(), 1e-9);
  fs::remove_all(tmp);
}

TEST(LightSubsetTool, BearDropsItsFirstTwentyImagesThenTakesTheSubset) {
  const fs::path cat = fs::absolute(diligentRoot() / "catPNG-crop");
  if (!fs::exists(cat / "filenames.txt")) GTEST_SKIP() << "DiLiGenT catPNG-crop not found under " << diligentRoot();
  const fs::path tmp = tempDir("bear");
  fs::create_directories(tmp / "root");
  fs::create_directory_symlink(cat, tmp / "root" / "bear");
  const auto r = runTool("clps-eval", (tmp / "root").string() + " -o " + (tmp / "out").string() + " --light-subset first:40");
  ASSERT_EQ(r.exitCode, 0) << r.output;
  const json o = readJson(tmp / "out" / "eval.json")["objects"][0];
  EXPECT_EQ(o["images"], 40);
  EXPECT_EQ(o["image_numbers"].front(), 21);
  EXPECT_EQ(o["image_numbers"].back(), 60);
  EXPECT_EQ(o["protocol"], "first 20 images dropped; lights first:40");
  const auto dropped = runTool("clps-eval", (tmp / "root").string() + " --light-subset 5,30,40");
  EXPECT_EQ(dropped.exitCode, 2) << dropped.output;
  EXPECT_NE(dropped.err.find("bear: --light-subset: image 5 is not loaded"), std::string::npos) << dropped.output;
  fs::remove_all(tmp);
}
