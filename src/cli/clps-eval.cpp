// clps-eval: every object folder under a DiLiGenT-style root, evaluated by one method against its
// ground truth: one row per object plus the mean, as a table on stdout and as CSV and JSON files;
// several --method names are each evaluated, side by side (one table and one output folder each);
// --report DIR writes the HTML report of them all (src/ps/report.cpp, docs/report.md).
// unet4d with several --k-test values evaluates them in one pass and writes one table and one
// output folder per value (OUT/k_test_K). --eval-stride S scores only the pixels whose row and
// column are multiples of S (and unet4d estimates only those), for quick runs on large scenes.
// Per-object protocol options are applied by folder name and reported in each row:
//   bear*     the first 20 images are dropped (they are corrupted; --bear-all keeps them);
//   harvest*  Normal_gt.mat is used as stored (needs no flip); --harvest-flip negates its n_y.
// --light-subset then picks the lights used among those left (bear: after its first 20 are
// dropped), --requantise simulates another export of every object's images (applied while
// loading, before the subset), and --analysis adds each object's error analysis (tables on stdout; with -o,
// OUT/<object>/analysis.json and analysis.md).
#include <algorithm>
#include <chrono>
#include <cstdint>
#include <cctype>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <nlohmann/json.hpp>
#include <optional>
#include <sstream>

#include "clps/cli/app.hpp"
#include "clps/cli/protocol_options.hpp"
#include "clps/ps/dataset_io.hpp"
#include "clps/ps/error_analysis.hpp"
#include "clps/ps/evaluation.hpp"
#include "clps/ps/report.hpp"
#include "clps/util/atomic_file.hpp"
#include "clps/util/paths.hpp"
#include "clps/util/progress.hpp"
#include "ps_methods.hpp"

namespace fs = std::filesystem;
using namespace clps;

namespace {

bool startsWith(const std::string& name, const std::string& prefix) {
  std::string lower = name;
  std::transform(lower.begin(), lower.end(), lower.begin(), [](unsigned char c) { return std::tolower(c); });
  return lower.rfind(prefix, 0) == 0;
}

struct Row {
  std::string object, protocol;
  int images = 0;
  ps::ErrorStats stats;
  double seconds = 0;  // the method's time on this object (loading excluded)
  nlohmann::json lights;                      // the light subset and the images used
  std::optional<ps::ErrorAnalysis> analysis;  // with --analysis
};

std::string fixed(double v, int digits) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.*f", digits, v);
  return buf;
}

std::string ordinal(int n) {
  const int tens = n % 100, units = n % 10;
  const char* suffix = tens >= 11 && tens <= 13 ? "th" : units == 1 ? "st" : units == 2 ? "nd" : units == 3 ? "rd" : "th";
  return std::to_string(n) + suffix;
}

// The table and each object's analysis tables (printed by the caller) and, to write when there is
// an output folder, eval.csv, eval.json and each object's analysis.json and analysis.md; built in
// memory so that nothing is written until every variant's files are ready.
struct Report {
  std::string table;
  std::vector<OutputFile> files;
  std::vector<std::pair<std::string, std::vector<OutputFile>>> objectFiles;  // (object, its files)
};
Report report(const std::string& root, const cli::MethodOptions& method, const std::string& subset,
              const ps::Requantisation& requantisation, size_t variant, const std::vector<Row>& rows) {
  Row mean{"mean", "", 0, {}, 0, {}, {}};
  for (const auto& r : rows) {
    mean.stats.mean += r.stats.mean / rows.size();
    mean.stats.median += r.stats.median / rows.size();
    mean.stats.under10 += r.stats.under10 / rows.size();
    mean.stats.under20 += r.stats.under20 / rows.size();
    mean.stats.under30 += r.stats.under30 / rows.size();
    mean.stats.pixels += r.stats.pixels;
  }

  // Table for people.
  size_t nameW = 6;
  for (const auto& r : rows) nameW = std::max(nameW, r.object.size());
  std::ostringstream table;
  char line[512];
  std::snprintf(line, sizeof line, "%-*s %6s %8s %8s %7s %7s %7s  %s\n", static_cast<int>(nameW), "object", "images",
                "mean", "median", "<10", "<20", "<30", "protocol");
  table << "method " << method.method;
  if (cli::variantCount(method) > 1) table << ", K_test " << method.kTests[variant];
  table << "\n" << line;
  auto print = [&](const Row& r) {
    std::snprintf(line, sizeof line, "%-*s %6s %8.2f %8.2f %6.1f%% %6.1f%% %6.1f%%  %s\n", static_cast<int>(nameW),
                  r.object.c_str(), r.images ? std::to_string(r.images).c_str() : "", r.stats.mean, r.stats.median,
                  100 * r.stats.under10, 100 * r.stats.under20, 100 * r.stats.under30, r.protocol.c_str());
    table << line;
  };
  for (const auto& r : rows) print(r);
  print(mean);
  Report result;
  auto analysisTitle = [&](const Row& r) { return r.object + ", " + cli::methodLabel(method, variant) + ", lights " + subset; };
  for (const auto& r : rows) {
    if (!r.analysis) continue;
    const std::string tables = ps::toMarkdown(*r.analysis, analysisTitle(r));
    table << "\n" << tables;
    nlohmann::json a = {{"object", r.object}, {"method", method.method}};
    cli::describeMethod(method, a, variant);
    a.update(r.lights);
    a["protocol"] = r.protocol;
    a["analysis"] = ps::toJson(*r.analysis);
    result.objectFiles.push_back({r.object, {{"analysis.json", cli::dumpJson(a)}, {"analysis.md", tables}}});
  }
  result.table = table.str();

  {
    std::string csv = "object,images,mean_deg,median_deg,under_10deg,under_20deg,under_30deg,pixels,protocol\n";
    nlohmann::json j;
    j["method"] = method.method;
    j["root"] = root;
    cli::describeMethod(method, j, variant);
    j["light_subset"] = subset;
    cli::describeRequantisation(requantisation, j);
    j["objects"] = nlohmann::json::array();
    for (const auto& r : rows) {
      csv += cli::csvField(r.object) + "," + std::to_string(r.images) + "," + fixed(r.stats.mean, 4) + "," + fixed(r.stats.median, 4) +
             "," + fixed(r.stats.under10, 4) + "," + fixed(r.stats.under20, 4) + "," + fixed(r.stats.under30, 4) + "," +
             std::to_string(r.stats.pixels) + ",\"" + r.protocol + "\"\n";  // protocols hold commas: always quoted
      nlohmann::json o = ps::toJson(r.stats);
      o["object"] = r.object;
      o["images"] = r.images;
      o["protocol"] = r.protocol;
      o["seconds"] = r.seconds;
      o.update(r.lights);
      j["objects"].push_back(o);
    }
    csv += "mean,," + fixed(mean.stats.mean, 4) + "," + fixed(mean.stats.median, 4) + "," + fixed(mean.stats.under10, 4) +
           "," + fixed(mean.stats.under20, 4) + "," + fixed(mean.stats.under30, 4) + "," + std::to_string(mean.stats.pixels) + ",\n";
    j["mean"] = ps::toJson(mean.stats);
    result.files = {{"eval.csv", csv}, {"eval.json", cli::dumpJson(j)}};
    return result;
  }
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Evaluate methods on every object folder under a DiLiGenT-style root"};
  std::string root, output, reportDir, referenceCsv;
  cli::MethodOptions method;
  std::vector<std::string> methodNames{"lstsq"};
  bool bearAll = false, harvestFlip = false, analysis = false;
  int stride = 1;
  double errorMax = 45.0;
  std::string subsetSpec = "all", requantiseSpec = "none";
  app.add_option("root", root, "folder whose sub-folders are objects (DiLiGenT or generic layout, with Normal_gt.mat)")->required();
  app.add_option("-o,--output", output,
                 "folder for eval.csv and eval.json, one sub-folder k_test_K per value when --k-test has several, one "
                 "sub-folder per method when --method has several (default: none, table only)");
  cli::addMethodOptions(app, method, &methodNames);
  cli::addDeviceOption(app, method.device);
  cli::addConvOption(app);
  app.add_flag("--bear-all", bearAll, "bear*: keep all images (default: drop the first 20)");
  app.add_flag("--harvest-flip", harvestFlip, "harvest*: negate the ground truth's n_y (default: as stored)");
  app.add_option("--eval-stride", stride, "score only pixels whose row and column are multiples of this")
      ->capture_default_str()->check(cli::integerAtLeast(1));
  cli::addLightSubsetOption(app, subsetSpec);
  cli::addRequantiseOption(app, requantiseSpec);
  app.add_flag("--analysis", analysis,
               "per object, the error analysis by brightest grey level, brightness decile, normal tilt and dark "
               "lights (stdout; with -o also OUT/<object>/analysis.json and analysis.md)");
  app.add_option("--report", reportDir, "folder for the HTML report: index.html and its PNG files (docs/report.md)");
  app.add_option("--reference", referenceCsv, "--report: reference figures for its summary table, a CSV file (docs/report.md)");
  app.add_option("--error-max", errorMax, "--report: degrees at the top of the error maps' colour scale")
      ->capture_default_str()->check(cli::positiveNumber());
  removeTemporariesOnSignal();
  return cli::run(app, argc, argv, [&] {
    // Every method named, checked before any work (an evaluation may take hours).
    std::vector<cli::MethodOptions> methods;
    for (const auto& name : methodNames) {
      cli::findMethod(name);
      for (const auto& m : methods)
        if (m.method == name) throw Error("--method names " + name + " twice");
      methods.push_back(method);
      methods.back().method = name;
      methods.back().unet4d.pixelStride = stride;
    }
    const ps::LightSubset subset = ps::parseLightSubset(subsetSpec);
    const ps::Requantisation requantisation = ps::parseRequantisation(requantiseSpec);
    if (!referenceCsv.empty() && reportDir.empty()) throw Error("--reference " + referenceCsv + ": goes with --report DIR");
    for (const auto& dir : {output, reportDir})
      if (!dir.empty() && paths::exists(dir) && !paths::isFolder(dir)) throw Error(dir + ": exists and is not a folder");
    ps::ReportOptions reportOptions;
    if (!referenceCsv.empty()) {
      reportOptions.reference = ps::readReferenceCsv(referenceCsv);
      reportOptions.referenceSource = fs::path(referenceCsv).filename().string();
    }
    for (auto& m : methods) cli::prepareMethod(m);  // the model and device, before the inputs
    if (!paths::isFolder(root)) throw ps::InputError(root + ": not a folder");
    std::vector<fs::path> objects;
    for (const auto& e : paths::listFolder(root))
      if (paths::isFolder(e) && ps::isObjectFolder(e)) objects.push_back(e);
    if (objects.empty()) throw ps::InputError(root + ": no object folders (sub-folders with filenames.txt or lights.txt)");

    reportOptions.title = "clps-eval: " + fs::path(root).filename().string();
    reportOptions.description = "root " + root + "; lights " + subset.spec + (stride > 1 ? "; every " + ordinal(stride) + " row and column scored" : "");
    reportOptions.errorMax = errorMax;
    ps::EvaluationReport html(reportOptions);
    std::vector<std::vector<std::vector<Row>>> rows;  // [method][variant][object]
    for (const auto& m : methods) rows.emplace_back(cli::variantCount(m));
    // On a terminal a progress line (rate, time left); elsewhere one line per object (not with --quiet).
    Progress progress("evaluating " + std::to_string(objects.size()) + " objects", objects.size(), !method.quiet);
    size_t done = 0;
    for (const auto& dir : objects) {
      const auto objectStart = std::chrono::steady_clock::now();
      const std::string name = dir.filename().string();
      ps::LoadOptions load;
      std::string protocol = "all images";
      if (startsWith(name, "bear") && !bearAll) load.dropFirst = 20, protocol = "first 20 images dropped";
      if (startsWith(name, "harvest")) {
        load.flipNormalsY = harvestFlip;
        protocol += harvestFlip ? "; ground truth n_y negated" : "; ground truth as stored";
      }
      load.keepRawImages = analysis;
      load.requantisation = requantisation;
      const ps::PhotometricData data = ps::applyLightSubset(ps::loadFolder(dir, load), subset);
      if (requantisation.active()) protocol += "; re-quantised " + requantisation.spec;
      if (subset.kind != ps::LightSubset::Kind::All) protocol += "; lights " + subset.spec;
      for (const auto& w : data.warnings) std::cerr << w << "\n";
      cli::reportRequantisation(requantisation, data);
      cli::reportLightSubset(subset, data);
      if (!data.hasNormals()) throw ps::InputError((dir / "Normal_gt.mat").string() + ": cannot read (missing): clps-eval needs ground truth");
      std::vector<uint8_t> scored = data.mask;
      if (stride > 1) {
        protocol += "; every " + ordinal(stride) + " row and column";
        for (int r = 0; r < data.height; ++r)
          for (int c = 0; c < data.width; ++c)
            if (!infer::onPixelGrid(r, c, stride)) scored[static_cast<size_t>(r) * data.width + c] = 0;
      }
      nlohmann::json lights;
      cli::describeLightSubset(subset, data, lights);
      std::vector<ps::MethodResult> results;
      std::string line;
      for (size_t mi = 0; mi < methods.size(); ++mi) {
        const auto start = std::chrono::steady_clock::now();
        const cli::Estimates estimates = cli::findMethod(methods[mi].method).solve(data, methods[mi]);
        const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
        for (size_t v = 0; v < estimates.size(); ++v) {
          auto errors = ps::angularErrorMap(estimates[v], data.normals, scored);
          const ps::ErrorStats stats = ps::errorStats(errors);
          rows[mi][v].push_back({name, protocol, data.numLights(), stats, seconds, lights, std::nullopt});
          if (analysis) rows[mi][v].back().analysis = ps::analyseErrors(data, errors);
          const std::string label = cli::methodLabel(methods[mi], v);
          line += (line.empty() ? "" : "; ") + label + " mean " + fixed(stats.mean, 2) + " deg";
          if (!reportDir.empty()) results.push_back({label, estimates[v], std::move(errors), stats});
        }
      }
      if (!reportDir.empty()) html.addObject(data, results);
      progress.advance();
      ++done;
      if (!method.quiet && !progress.drawing())
        std::cerr << "[" << done << "/" << objects.size() << "] " << name << ": " << line << " ("
                  << fixed(std::chrono::duration<double>(std::chrono::steady_clock::now() - objectStart).count(), 1) << " s)\n";
    }
    progress.finish();
    std::vector<std::vector<Report>> reports(methods.size());
    for (size_t mi = 0; mi < methods.size(); ++mi)
      for (size_t v = 0; v < rows[mi].size(); ++v) {
        reports[mi].push_back(report(root, methods[mi], subset.spec, requantisation, v, rows[mi][v]));
        std::cout << reports[mi].back().table << std::flush;
      }
    if (!output.empty()) {
      // One method: OUT; several: OUT/<method> each. In it, one variant: eval.*; several:
      // k_test_K/eval.* each. An eval.* above them from an earlier run of another shape is
      // removed (it would read as this run's result).
      for (size_t mi = 0; mi < methods.size(); ++mi) {
        const fs::path base = methods.size() == 1 ? fs::path(output) : fs::path(output) / methods[mi].method;
        for (size_t v = 0; v < reports[mi].size(); ++v) {
          const fs::path folder = reports[mi].size() == 1 ? base : base / cli::variantName(methods[mi], v);
          for (const auto& [object, files] : reports[mi][v].objectFiles) writeOutputFiles(folder / object, files);
          writeOutputFiles(folder, reports[mi][v].files);
        }
        if (reports[mi].size() > 1) writeOutputFiles(base, {}, {"eval.csv", "eval.json"});
      }
      if (methods.size() > 1) writeOutputFiles(output, {}, {"eval.csv", "eval.json"});
    }
    if (!reportDir.empty()) {
      html.write(reportDir);
      std::cerr << "report: " << (fs::path(reportDir) / "index.html").string() << "\n";
    }
    return 0;
  });
}
