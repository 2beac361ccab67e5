// clps-infer and clps-eval --requantise as a user runs them, on a rendered 16-bit scene
// (clps-render): the run says and records the export (stats.json, eval.json, the protocol, the
// analysis's 8-bit depth and grey levels); it changes the result, and both tools agree on it;
// bad specs and an export that leaves every image black exit 2 writing nothing. (The exact values
// of an export: tests/ps/test_requantisation.cpp.)
#include <gtest/gtest.h>

#include <filesystem>
#include <nlohmann/json.hpp>

#include "support/files.hpp"
#include "support/run_tool.hpp"

using clps::testing::readFile;
using clps::testing::runTool;
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

json readJson(const fs::path& p) { return json::parse(readFile(p)); }

// A 40 x 40 scene of 12 lights in the DiLiGenT layout, 16-bit, with ground truth.
fs::path renderScene(const fs::path& dir) {
  const auto r = runTool("clps-render", "scene " + dir.string() + " --size 40 --lights 12 --seed 7");
  EXPECT_EQ(r.exitCode, 0) << r.output;
  return dir;
}

}  // namespace

TEST(RequantiseTool, InferAndEvalRecordTheExportAndAgreeOnIt) {
  const fs::path tmp = clps::testing::freshTempDir("requantise-run");
  const fs::path scene = renderScene(tmp / "root" / "scene");
  const auto plain = runTool("clps-infer", scene.string() + " -o " + (tmp / "plain").string() + " --analysis");
  ASSERT_EQ(plain.exitCode, 0) << plain.output;
  EXPECT_EQ(readJson(tmp / "plain" / "stats.json")["requantise"], "none");
  EXPECT_EQ(readJson(tmp / "plain" / "analysis.json")["analysis"]["bit_depth"], 16);

  const auto dark = runTool("clps-infer", scene.string() + " -o " + (tmp / "dark").string() + " --requantise 8:0.1 --analysis");
  ASSERT_EQ(dark.exitCode, 0) << dark.output;
  EXPECT_NE(dark.err.find("scene: images re-quantised to 8 bits at exposure 0.1"), std::string::npos) << dark.output;
  const json stats = readJson(tmp / "dark" / "stats.json");
  EXPECT_EQ(stats["requantise"], "8:0.1");
  const json a = readJson(tmp / "dark" / "analysis.json")["analysis"];
  EXPECT_EQ(a["bit_depth"], 8);
  // A tenth of the exposure: no pixel brighter than a tenth of full scale (25.5 levels, rounded).
  EXPECT_LE(a["object_brightest_level8"].get<double>(), 26.001) << a.dump();
  EXPECT_GT(a["object_brightest_level8"].get<double>(), 5.0) << a.dump();
  EXPECT_NE(readFile(tmp / "dark" / "normal.npy"), readFile(tmp / "plain" / "normal.npy"));
  EXPECT_GT(stats["stats"]["mean_deg"].get<double>(), readJson(tmp / "plain" / "stats.json")["stats"]["mean_deg"].get<double>());

  const auto eval = runTool("clps-eval", (tmp / "root").string() + " -o " + (tmp / "eval").string() + " --requantise 8:0.1");
  ASSERT_EQ(eval.exitCode, 0) << eval.output;
  EXPECT_NE(eval.out.find("all images; re-quantised 8:0.1"), std::string::npos) << eval.out;
  const json j = readJson(tmp / "eval" / "eval.json");
  EXPECT_EQ(j["requantise"], "8:0.1");
  EXPECT_EQ(j["objects"][0]["protocol"], "all images; re-quantised 8:0.1");
  EXPECT_NEAR(j["objects"][0]["mean_deg"].get<double>(), stats["stats"]["mean_deg"].get<double>(), 1e-9);
  fs::remove_all(tmp);
}

TEST(RequantiseTool, BadSpecsAndAnAllBlackExportExitTwoWritingNothing) {
  const fs::path tmp = clps::testing::freshTempDir("requantise-bad");
  const fs::path scene = renderScene(tmp / "root" / "scene");
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"--requantise 12", "--requantise '12': BITS must be 8 or 16"},
      {"--requantise 8:0", "--requantise '8:0': EXPOSURE must be a positive number"},
      {"--requantise 8:x", "--requantise '8:x': EXPOSURE must be a positive number"},
      {"--requantise 8:1e-6", scene.string() + ": --requantise 8:1e-6 rounds every image to black inside the mask"},
  };
  for (const auto& [args, message] : cases) {
    SCOPED_TRACE(args);
    const auto r = runTool("clps-infer", scene.string() + " " + args + " -o " + (tmp / "out").string());
    EXPECT_EQ(r.exitCode, 2) << r.output;
    EXPECT_NE(r.err.find(message), std::string::npos) << r.output;
    EXPECT_FALSE(fs::exists(tmp / "out"));
    const auto e = runTool("clps-eval", (tmp / "root").string() + " " + args + " -o " + (tmp / "eval").string());
    EXPECT_EQ(e.exitCode, 2) << e.output;
    EXPECT_NE(e.err.find(message), std::string::npos) << e.output;
    EXPECT_FALSE(fs::exists(tmp / "eval"));
  }
  fs::remove_all(tmp);
}
