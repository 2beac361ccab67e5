// The HTML report as a person sees it, in headless Chromium: clps-eval --report on a root of
// rendered spheres and clps-infer --report on one of them. Every picture loads (the report's
// script counts those not complete or of zero natural size), the summary table's figures are
// those of eval.json / stats.json, the reference CSV's figures are shown, and a screenshot is not
// blank. Skipped with the reason where Chromium is missing (scripts/bootstrap.sh --test installs it).
#include <gtest/gtest.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <regex>
#include <string>

#include "support/files.hpp"
#include "support/run_tool.hpp"

using clps::testing::readFile;
using clps::testing::runCommand;
using clps::testing::runTool;
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

std::string chromium() {
  for (const char* name : {"chromium", "chromium-browser", "google-chrome"})
    if (runCommand(std::string("command -v ") + name + " >/dev/null 2>&1").exitCode == 0) return name;
  return {};
}

// Chromium's flags for a run without a display, a GPU or a sandbox (root in CI); the virtual
// time budget lets the page's load event (and its script) run before the DOM is dumped.
std::string headless(const std::string& browser, const fs::path& profile) {
  return browser + " --headless --disable-gpu --no-sandbox --no-first-run --user-data-dir=" + profile.string() +
         " --virtual-time-budget=10000 ";
}

std::string twoDecimals(double v) {
  char text[32];
  std::snprintf(text, sizeof text, "%.2f", v);
  return text;
}
std::string oneDecimal(double v) {
  char text[32];
  std::snprintf(text, sizeof text, "%.1f", v);
  return text;
}

// The summary's cells as the browser has them: (object, method, stat) -> text.
std::map<std::tuple<std::string, std::string, std::string>, std::string> cells(const std::string& dom) {
  std::map<std::tuple<std::string, std::string, std::string>, std::string> out;
  static const std::regex cell(R"re(<td class="num" data-object="([^"]*)" data-method="([^"]*)" data-stat="([^"]*)">([^<]*)</td>)re");
  for (auto it = std::sregex_iterator(dom.begin(), dom.end(), cell); it != std::sregex_iterator(); ++it)
    out[{(*it)[1].str(), (*it)[2].str(), (*it)[3].str()}] = (*it)[4].str();
  return out;
}

// What the report's script wrote: pictures counted and those that did not load.
void expectEveryPictureLoaded(const std::string& dom, int expected) {
  std::smatch m;
  ASSERT_TRUE(std::regex_search(dom, m, std::regex(R"re(<p id="clps-status"[^>]*>([^<]*)</p>)re"))) << dom;
  EXPECT_EQ(m[1].str(), "pictures: all " + std::to_string(expected) + " loaded") << m[0];
  const std::string tag = m[0].str();
  EXPECT_NE(tag.find("data-broken=\"0\""), std::string::npos) << tag;
}

// A screenshot that is not blank: many distinct grey levels, not one colour.
void expectNotBlank(const fs::path& png) {
  const cv::Mat img = cv::imread(png.string(), cv::IMREAD_COLOR);
  ASSERT_FALSE(img.empty()) << png << " did not decode";
  EXPECT_GT(img.cols, 500);
  cv::Scalar mean, dev;
  cv::meanStdDev(img, mean, dev);
  EXPECT_GT(dev[0] + dev[1] + dev[2], 30.0) << png << ": nearly one colour";
}

}  // namespace

TEST(ReportInBrowser, EvalReportShowsEveryPictureAndTheFiguresOfEvalJson) {
  const std::string browser = chromium();
  if (browser.empty()) GTEST_SKIP() << "Chromium not found (scripts/bootstrap.sh --test installs Debian's chromium)";
  const fs::path tmp = clps::testing::freshTempDir("report-browser");
  for (int i = 0; i < 2; ++i) {
    const auto r = runTool("clps-render", "scene " + (tmp / "root" / ("sphere-" + std::to_string(i))).string() +
                                              " --size 24 --shape sphere --lights 24 --seed " + std::to_string(21 + i));
    ASSERT_EQ(r.exitCode, 0) << r.output;
  }
  std::ofstream(tmp / "paper.csv") << "# per-object figures of a paper\nobject,method,mean_deg,median_deg,under_10deg\n"
                                      "sphere-0,paper,3.25,2.5,0.875\nmean,paper,4.5,,\n";
  const auto r = runTool("clps-eval", (tmp / "root").string() + " --method lstsq robust -o " + (tmp / "out").string() +
                                          " --report " + (tmp / "report").string() + " --reference " + (tmp / "paper.csv").string());
  ASSERT_EQ(r.exitCode, 0) << r.output;
  ASSERT_TRUE(fs::exists(tmp / "report" / "index.html"));

  const auto dump = runCommand(headless(browser, tmp / "profile") + "--dump-dom file://" + (tmp / "report" / "index.html").string() +
                               " 2>/dev/null");
  ASSERT_EQ(dump.exitCode, 0) << dump.output;
  // Per object: input, ground truth, and per method normals and errors.
  expectEveryPictureLoaded(dump.out, 2 * (2 + 2 * 2));
  const auto shown = cells(dump.out);
  for (const char* method : {"lstsq", "robust"}) {
    const json j = json::parse(readFile(tmp / "out" / method / "eval.json"));
    std::vector<std::pair<std::string, json>> rows;
    for (const auto& o : j["objects"]) rows.push_back({o["object"].get<std::string>(), o});
    rows.push_back({"mean", j["mean"]});
    for (const auto& [object, o] : rows) {
      SCOPED_TRACE(object + " " + method);
      EXPECT_EQ(shown.at({object, method, "mean"}), twoDecimals(o["mean_deg"].get<double>()));
      EXPECT_EQ(shown.at({object, method, "median"}), twoDecimals(o["median_deg"].get<double>()));
      EXPECT_EQ(shown.at({object, method, "under10"}), oneDecimal(100 * o["under_10deg"].get<double>()));
      EXPECT_EQ(shown.at({object, method, "under20"}), oneDecimal(100 * o["under_20deg"].get<double>()));
    }
  }
  // The reference's figures beside them, its mean row in the mean row.
  EXPECT_NE(dump.out.find("paper (reference)"), std::string::npos);
  EXPECT_NE(dump.out.find("<td class=\"num ref\">3.25</td><td class=\"num ref\">2.50</td><td class=\"num ref\">87.5</td>"),
            std::string::npos);
  EXPECT_NE(dump.out.find("<td class=\"num ref\">4.50</td>"), std::string::npos);
  EXPECT_NE(dump.out.find("<svg class=\"hist\""), std::string::npos) << "no histogram";

  const auto shot = runCommand(headless(browser, tmp / "profile") + "--window-size=1200,900 --screenshot=" +
                               (tmp / "shot.png").string() + " file://" + (tmp / "report" / "index.html").string() + " 2>&1");
  ASSERT_EQ(shot.exitCode, 0) << shot.output;
  expectNotBlank(tmp / "shot.png");

  // Written again with one method: the other method's pictures of the first report are gone.
  const auto again = runTool("clps-eval", (tmp / "root").string() + " --method lstsq --report " + (tmp / "report").string());
  ASSERT_EQ(again.exitCode, 0) << again.output;
  EXPECT_FALSE(fs::exists(tmp / "report" / "1-sphere-0-m2-normal.png"));
  EXPECT_TRUE(fs::exists(tmp / "report" / "1-sphere-0-m1-normal.png"));
}

TEST(ReportInBrowser, InferReportOfOneObjectShowsTheFiguresOfStatsJson) {
  const std::string browser = chromium();
  if (browser.empty()) GTEST_SKIP() << "Chromium not found (scripts/bootstrap.sh --test installs Debian's chromium)";
  const fs::path tmp = clps::testing::freshTempDir("report-browser-infer");
  const fs::path object = tmp / "sphere";
  const auto rendered = runTool("clps-render", "scene " + object.string() + " --size 24 --shape sphere --lights 24 --seed 5");
  ASSERT_EQ(rendered.exitCode, 0) << rendered.output;
  const auto r = runTool("clps-infer", object.string() + " --method lstsq -o " + (tmp / "out").string() + " --report " +
                                           (tmp / "report").string());
  ASSERT_EQ(r.exitCode, 0) << r.output;
  const auto dump = runCommand(headless(browser, tmp / "profile") + "--dump-dom file://" + (tmp / "report" / "index.html").string() +
                               " 2>/dev/null");
  ASSERT_EQ(dump.exitCode, 0) << dump.output;
  expectEveryPictureLoaded(dump.out, 4);
  const json s = json::parse(readFile(tmp / "out" / "stats.json"))["stats"];
  const auto shown = cells(dump.out);
  EXPECT_EQ(shown.at({"sphere", "lstsq", "mean"}), twoDecimals(s["mean_deg"].get<double>()));
  EXPECT_EQ(shown.at({"sphere", "lstsq", "under20"}), oneDecimal(100 * s["under_20deg"].get<double>()));
}

TEST(ReportOptions, BadReferenceCsvExitsTwoNamingFileAndLine) {
  const fs::path tmp = clps::testing::freshTempDir("report-bad-reference");
  const fs::path object = clps::testing::writeLambertianSphere(tmp / "sphere");
  std::ofstream(tmp / "bad.csv") << "object,method,mean_deg\nsphere,paper,abc\n";
  const auto r = runTool("clps-infer", object.string() + " -o " + (tmp / "out").string() + " --report " +
                                           (tmp / "report").string() + " --reference " + (tmp / "bad.csv").string());
  EXPECT_EQ(r.exitCode, 2) << r.output;
  EXPECT_NE(r.err.find((tmp / "bad.csv").string() + ":2: column mean_deg: 'abc' is not a number"), std::string::npos) << r.err;
  EXPECT_FALSE(fs::exists(tmp / "report"));
  std::ofstream(tmp / "no-mean.csv") << "object,method\nsphere,paper\n";
  const auto m = runTool("clps-infer", object.string() + " -o " + (tmp / "out").string() + " --report " +
                                           (tmp / "report").string() + " --reference " + (tmp / "no-mean.csv").string());
  EXPECT_EQ(m.exitCode, 2) << m.output;
  EXPECT_NE(m.err.find("no-mean.csv:1: the header has no column 'mean_deg'"), std::string::npos) << m.err;
  const auto alone = runTool("clps-infer", object.string() + " -o " + (tmp / "out").string() + " --reference " + (tmp / "bad.csv").string());
  EXPECT_EQ(alone.exitCode, 2) << alone.output;
  EXPECT_NE(alone.err.find("goes with --report"), std::string::npos) << alone.err;
}
