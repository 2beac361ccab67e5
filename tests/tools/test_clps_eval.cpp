// clps-eval as a user runs it: a DiLiGenT-style root whose objects are the development crops
// under the names bear and harvest (symbolic links), so the by-name protocol options show in the
// output; CSV and JSON files; the error paths (no objects, no ground truth).
#include <gtest/gtest.h>
#include <unistd.h>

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

namespace {

fs::path diligentRoot() {
  const char* env = std::getenv("CLPS_DILIGENT_DIR");
  return env && *env ? fs::path(env) : fs::path(CLPS_SOURCE_DIR) / ".." / "shared" / "data" / "diligent";
}

fs::path tempDir(const std::string& tag) { return clps::testing::freshTempDir("eval-" + tag); }

// A root with bear -> catPNG-crop and harvest -> pot1PNG-crop; empty path when the data is absent.
fs::path protocolRoot(const std::string& tag) {
  const fs::path cat = fs::absolute(diligentRoot() / "catPNG-crop"), pot = fs::absolute(diligentRoot() / "pot1PNG-crop");
  if (!fs::exists(cat / "filenames.txt") || !fs::exists(pot / "filenames.txt")) return {};
  const fs::path root = tempDir(tag);
  fs::create_directory_symlink(cat, root / "bear");
  fs::create_directory_symlink(pot, root / "harvest");
  fs::create_directory(root / "not-an-object");  // ignored: no filenames.txt / lights.txt
  return root;
}

}  // namespace

TEST(ClpsEval, OneRowPerObjectPlusTheMeanWithProtocolsReported) {
  const fs::path root = protocolRoot("rows");
  if (root.empty()) GTEST_SKIP() << "DiLiGenT crops not found under " << diligentRoot() << " (set CLPS_DILIGENT_DIR)";
  const fs::path out = root.parent_path() / (root.filename().string() + "-out");
  const auto r = runTool("clps-eval", root.string() + " -o " + out.string());
  ASSERT_EQ(r.exitCode, 0) << r.output;
  EXPECT_NE(r.out.find("bear"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("first 20 images dropped"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("ground truth as stored"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("mean"), std::string::npos) << r.out;
  EXPECT_EQ(r.out.find("not-an-object"), std::string::npos) << r.out;
  const auto j = nlohmann::json::parse(readFile(out / "eval.json"));
  ASSERT_EQ(j["objects"].size(), 2u);
  EXPECT_EQ(j["objects"][0]["object"], "bear");
  EXPECT_EQ(j["objects"][0]["images"], 76);
  EXPECT_EQ(j["objects"][1]["object"], "harvest");
  EXPECT_EQ(j["objects"][1]["images"], 96);
  const double a = j["objects"][0]["mean_deg"], b = j["objects"][1]["mean_deg"];
  EXPECT_NEAR(j["mean"]["mean_deg"].get<double>(), (a + b) / 2, 1e-9);
  EXPECT_NEAR(b, 10.08, 0.5);  // pot1 crop, lstsq (data README's recomputation)
  const std::string csv = readFile(out / "eval.csv");
  EXPECT_EQ(std::count(csv.begin(), csv.end(), '\n'), 4) << csv;  // header, 2 objects, mean
  EXPECT_EQ(csv.rfind("object,images,mean_deg", 0), 0u) << csv;
  EXPECT_NE(csv.find("\nmean,"), std::string::npos) << csv;

  const auto all = runTool("clps-eval", root.string() + " --bear-all --harvest-flip --method robust");
  ASSERT_EQ(all.exitCode, 0) << all.output;
  EXPECT_NE(all.out.find("method robust"), std::string::npos) << all.out;
  EXPECT_NE(all.out.find("ground truth n_y negated"), std::string::npos) << all.out;
  EXPECT_EQ(all.out.find("first 20 images dropped"), std::string::npos) << all.out;
  fs::remove_all(root);
  fs::remove_all(out);
}

TEST(ClpsEval, RootWithoutObjectsOrGroundTruthExitsTwo) {
  const fs::path root = tempDir("empty");
  auto r = runTool("clps-eval", root.string());
  EXPECT_EQ(r.exitCode, 2) << r.output;
  EXPECT_NE(r.err.find("no object folders"), std::string::npos) << r.output;
  r = runTool("clps-eval", (root / "missing").string());
  EXPECT_EQ(r.exitCode, 2) << r.output;
  EXPECT_NE(r.err.find("not a folder"), std::string::npos) << r.output;
  // A generic-layout object without Normal_gt.mat cannot be evaluated.
  fs::create_directories(root / "obj");
  std::ofstream(root / "obj" / "lights.txt") << "a.pgm 0 0 1\nb.pgm 0.3 0 0.9539392\nc.pgm 0 0.3 0.9539392\n";
  for (const char* n : {"a.pgm", "b.pgm", "c.pgm"}) std::ofstream(root / "obj" / n, std::ios::binary) << "P5\n2 2\n255\n\x10\x20\x30\x40";
  r = runTool("clps-eval", root.string() + " -o " + (root / "out").string());
  EXPECT_EQ(r.exitCode, 2) << r.output;
  EXPECT_NE(r.err.find("Normal_gt.mat"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(root / "out" / "eval.csv"));

  // An output path that is a file fails before any object is read.
  std::ofstream(root / "taken") << "a file";
  r = runTool("clps-eval", root.string() + " -o " + (root / "taken").string());
  EXPECT_EQ(r.exitCode, 2) << r.output;
  EXPECT_NE(r.err.find("taken: exists and is not a folder"), std::string::npos) << r.output;
  EXPECT_EQ(r.err.find("Normal_gt.mat"), std::string::npos) << "no object was read: " << r.output;
  fs::remove_all(root);
}
