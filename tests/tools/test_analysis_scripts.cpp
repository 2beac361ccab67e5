// The scripts that choose and document models (docs/model-card.md) as their user runs them, on a
// root of rendered objects in place of ../shared/data/diligent (CLPS_DILIGENT_DIR), so that they
// are checked where DiLiGenT is absent: scripts/compare-models.sh prints clps-infer's mean error
// per object and their mean; scripts/analyse.sh --out writes the summary of its clps-eval runs
// (the figures of their eval.json), keeps finished runs when run again, and refuses bad
// arguments with exit 2.
// CLPS_TEST_LABEL_DEVICE
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>

#include "support/files.hpp"
#include "support/run_tool.hpp"

using clps::testing::readFile;
using clps::testing::runCommand;
using clps::testing::runTool;
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

const fs::path kSource = CLPS_SOURCE_DIR;
const std::string kModel = (kSource / "models" / "clps-default.safetensors").string();

json readJson(const fs::path& p) { return json::parse(readFile(p)); }

std::string twoDecimals(double v) {
  char text[32];
  std::snprintf(text, sizeof text, "%.2f", v);
  return text;
}

// A root of rendered objects in the DiLiGenT layout with ground truth: small spheres (about 250
// pixels each, so that unet4d takes seconds), 48 lights, so that first:40 is a subset. The names
// are unique to this test: analyse.sh links each object under out/analysis-roots/<name>.
fs::path renderRoot(const fs::path& root, int objects) {
  for (int i = 0; i < objects; ++i) {
    const fs::path dir = root / ("clps-scripts-test-" + std::to_string(i));
    const auto r = runTool("clps-render", "scene " + dir.string() + " --size 20 --shape sphere --lights 48 --seed " +
                                              std::to_string(11 + i));
    EXPECT_EQ(r.exitCode, 0) << r.output;
  }
  return root;
}

// A script of scripts/ with the built tools and the rendered root.
clps::testing::ToolResult runScript(const std::string& script, const fs::path& root, const std::string& args) {
  const std::string build = fs::path(clps::testing::toolPath("clps-infer")).parent_path().string();
  return runCommand("CLPS_BUILD_DIR=" + build + " CLPS_DILIGENT_DIR=" + root.string() + " " +
                    (kSource / "scripts" / script).string() + " " + args);
}

}  // namespace

TEST(AnalysisScripts, CompareModelsPrintsClpsInfersMeanErrorPerObjectAndTheirMean) {
  const fs::path tmp = clps::testing::freshTempDir("scripts-compare");
  const fs::path root = renderRoot(tmp / "root", 2);
  const auto r = runScript("compare-models.sh", root, kModel);
  ASSERT_EQ(r.exitCode, 0) << r.output;
  EXPECT_NE(r.out.find("| model (K_test 1) | clps-scripts-test-0 | clps-scripts-test-1 | mean |"), std::string::npos)
      << r.out;
  // The row's figures are those clps-infer writes for the same model and K_test.
  double sum = 0;
  std::string row = "| " + kModel + " |";
  for (int i = 0; i < 2; ++i) {
    const std::string name = "clps-scripts-test-" + std::to_string(i);
    const auto infer = runTool("clps-infer", (root / name).string() + " --method unet4d --model " + kModel +
                                                 " --k-test 1 -o " + (tmp / name).string());
    ASSERT_EQ(infer.exitCode, 0) << infer.output;
    const double mean = readJson(tmp / name / "stats.json")["stats"]["mean_deg"].get<double>();
    sum += mean;
    row += " " + twoDecimals(mean) + " |";
  }
  row += " " + twoDecimals(sum / 2) + " |";
  EXPECT_NE(r.out.find(row), std::string::npos) << "expected the row\n" << row << "\nin\n" << r.out;
}

TEST(AnalysisScripts, CompareModelsRefusesBadArgumentsWithExitTwo) {
  const fs::path tmp = clps::testing::freshTempDir("scripts-compare-bad");
  const fs::path root = renderRoot(tmp / "root", 1);
  const auto none = runScript("compare-models.sh", root, "");
  EXPECT_EQ(none.exitCode, 2) << none.output;
  EXPECT_NE(none.err.find("usage: scripts/compare-models.sh"), std::string::npos) << none.output;
  const auto missing = runScript("compare-models.sh", root, (tmp / "no-such.safetensors").string());
  EXPECT_EQ(missing.exitCode, 2) << missing.output;
  EXPECT_NE(missing.err.find("no model file " + (tmp / "no-such.safetensors").string()), std::string::npos)
      << missing.output;
  const auto badK = runScript("compare-models.sh", root, "--k-test 0 " + kModel);
  EXPECT_EQ(badK.exitCode, 2) << badK.output;
  EXPECT_NE(badK.err.find("--k-test must be a positive integer, not '0'"), std::string::npos) << badK.output;
  const auto noRoot = runScript("compare-models.sh", tmp / "no-root", kModel);
  EXPECT_EQ(noRoot.exitCode, 2) << noRoot.output;
  EXPECT_NE(noRoot.err.find("no DiLiGenT folder"), std::string::npos) << noRoot.output;
}

TEST(AnalysisScripts, AnalyseSummarisesEveryRunAndKeepsThemWhenRunAgain) {
  const fs::path tmp = clps::testing::freshTempDir("scripts-analyse");
  const fs::path root = renderRoot(tmp / "root", 1);
  const std::string name = "clps-scripts-test-0";
  const fs::path out = tmp / "candidate";
  const std::string args = kModel + " --subset-objects " + name + " --out " + out.string();
  const auto r = runScript("analyse.sh", root, args);
  ASSERT_EQ(r.exitCode, 0) << r.output;

  // Six runs (least squares and the model; all lights, even:10, first:40), each a clps-eval
  // folder whose eval.json says its method and subset; the summary's row holds their means.
  std::string row = "| " + name + " |";
  for (const std::string method : {"lstsq", "unet4d"})
    for (const std::string subset : {"all", "even:10", "first:40"}) {
      std::string folder = method + "-" + subset;
      folder.erase(std::remove(folder.begin(), folder.end(), ':'), folder.end());
      const fs::path evalJson = out / "analysis-raw" / name / folder / "eval.json";
      ASSERT_TRUE(fs::exists(evalJson)) << evalJson << "\n" << r.output;
      const json e = readJson(evalJson);
      EXPECT_EQ(e["method"], method);
      EXPECT_EQ(e["light_subset"], subset);
      EXPECT_TRUE(fs::exists(evalJson.parent_path() / name / "analysis.md")) << evalJson.parent_path();
      row += " " + twoDecimals(e["objects"][0]["mean_deg"].get<double>()) + " |";
    }
  // analyse.sh orders the methods by name ("lstsq" before "unet4d K=1").
  const std::string summary = readFile(out / "analysis.md");
  EXPECT_NE(summary.find(row), std::string::npos) << "expected the row\n" << row << "\nin\n" << summary;
  EXPECT_NE(summary.find("| object | lstsq, all | lstsq, even:10 | lstsq, first:40 | unet4d K=1, all |"),
            std::string::npos)
      << summary;
  // The measurements page of the same runs, every table in it.
  int pages = 0;
  for (const auto& f : fs::directory_iterator(out / "measurements"))
    if (f.path().filename().string().find("-analysis.md") != std::string::npos) {
      ++pages;
      const std::string page = readFile(f.path());
      EXPECT_NE(page.find("| " + name + " | unet4d K=1 | first:40 |"), std::string::npos) << page;
    }
  EXPECT_EQ(pages, 1);

  // Run again: every run is kept (resumable), and the summary is the same.
  const auto again = runScript("analyse.sh", root, args);
  ASSERT_EQ(again.exitCode, 0) << again.output;
  size_t kept = 0;
  for (size_t at = 0; (at = again.out.find("done, kept", at)) != std::string::npos; ++at) ++kept;
  EXPECT_EQ(kept, 6u) << again.out;
  EXPECT_EQ(readFile(out / "analysis.md"), summary);
  fs::remove_all(kSource / "out" / "analysis-roots" / name);  // the script's links to this test's folder
}

TEST(AnalysisScripts, AnalyseRefusesBadArgumentsWithExitTwo) {
  const fs::path tmp = clps::testing::freshTempDir("scripts-analyse-bad");
  const fs::path root = renderRoot(tmp / "root", 1);
  const auto missing = runScript("analyse.sh", root, (tmp / "no-such.safetensors").string() + " --out " + tmp.string());
  EXPECT_EQ(missing.exitCode, 2) << missing.output;
  EXPECT_NE(missing.err.find("no model file " + (tmp / "no-such.safetensors").string()), std::string::npos)
      << missing.output;
  const auto badK = runScript("analyse.sh", root, kModel + " --k-test x --out " + tmp.string());
  EXPECT_EQ(badK.exitCode, 2) << badK.output;
  EXPECT_NE(badK.err.find("--k-test must be a positive integer, not 'x'"), std::string::npos) << badK.output;
  EXPECT_FALSE(fs::exists(tmp / "analysis.md"));
}
