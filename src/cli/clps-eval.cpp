// clps-eval: every object folder under a DiLiGenT-style root, evaluated by one method against its
// ground truth: one row per object plus the mean, as a table on stdout and as CSV and JSON files.
// Per-object protocol options are applied by folder name and reported in each row:
//   bear*     the first 20 images are dropped (they are corrupted; --bear-all keeps them);
//   harvest*  Normal_gt.mat is used as stored (needs no flip); --harvest-flip negates its n_y.
#include <algorithm>
#include <chrono>
#include <cctype>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "clps/cli/app.hpp"
#include "clps/ps/dataset_io.hpp"
#include "clps/ps/evaluation.hpp"
#include "clps/util/atomic_file.hpp"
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
};

std::string fixed(double v, int digits) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.*f", digits, v);
  return buf;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"Evaluate a method on every object folder under a DiLiGenT-style root"};
  std::string root, output;
  cli::MethodOptions method;
  bool bearAll = false, harvestFlip = false;
  app.add_option("root", root, "folder whose sub-folders are objects (DiLiGenT or generic layout, with Normal_gt.mat)")->required();
  app.add_option("-o,--output", output, "folder for eval.csv and eval.json (default: none, table only)");
  cli::addMethodOptions(app, method);
  cli::addDeviceOption(app, method.device);
  app.add_flag("--bear-all", bearAll, "bear*: keep all images (default: drop the first 20)");
  app.add_flag("--harvest-flip", harvestFlip, "harvest*: negate the ground truth's n_y (default: as stored)");
  return cli::run(app, argc, argv, [&] {
    const cli::Method& m = cli::findMethod(method.method);
    cli::prepareMethod(method);  // the model and device, before the inputs
    if (!fs::is_directory(root)) throw ps::InputError(root + ": not a folder");
    std::vector<fs::path> objects;
    for (const auto& e : fs::directory_iterator(root)) {
      if (!e.is_directory()) continue;
      if (ps::isObjectFolder(e.path())) objects.push_back(e.path());
    }
    std::sort(objects.begin(), objects.end());
    if (objects.empty()) throw ps::InputError(root + ": no object folders (sub-folders with filenames.txt or lights.txt)");

    std::vector<Row> rows;
    Progress progress("evaluating " + std::to_string(objects.size()) + " objects", objects.size());
    for (const auto& dir : objects) {
      const std::string name = dir.filename().string();
      ps::LoadOptions load;
      std::string protocol = "all images";
      if (startsWith(name, "bear") && !bearAll) load.dropFirst = 20, protocol = "first 20 images dropped";
      if (startsWith(name, "harvest")) {
        load.flipNormalsY = harvestFlip;
        protocol += harvestFlip ? "; ground truth n_y negated" : "; ground truth as stored";
      }
      const ps::PhotometricData data = ps::loadFolder(dir, load);
      for (const auto& w : data.warnings) std::cerr << w << "\n";
      if (!data.hasNormals()) throw ps::InputError((dir / "Normal_gt.mat").string() + ": cannot read (missing): clps-eval needs ground truth");
      const auto start = std::chrono::steady_clock::now();
      const auto normals = m.solve(data, method);
      const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      rows.push_back({name, protocol, data.numLights(), ps::errorStats(ps::angularErrorMap(normals, data.normals, data.mask)),
                      seconds});
      progress.advance();
    }
    progress.finish();

    Row mean{"mean", "", 0, {}};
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
    table << "method " << m.name << "\n" << line;
    auto print = [&](const Row& r) {
      std::snprintf(line, sizeof line, "%-*s %6s %8.2f %8.2f %6.1f%% %6.1f%% %6.1f%%  %s\n", static_cast<int>(nameW),
                    r.object.c_str(), r.images ? std::to_string(r.images).c_str() : "", r.stats.mean, r.stats.median,
                    100 * r.stats.under10, 100 * r.stats.under20, 100 * r.stats.under30, r.protocol.c_str());
      table << line;
    };
    for (const auto& r : rows) print(r);
    print(mean);
    std::cout << table.str() << std::flush;

    if (!output.empty()) {
      std::string csv = "object,images,mean_deg,median_deg,under_10deg,under_20deg,under_30deg,pixels,protocol\n";
      nlohmann::json j;
      j["method"] = m.name;
      j["root"] = root;
      cli::describeMethod(method, j);
      j["objects"] = nlohmann::json::array();
      for (const auto& r : rows) {
        csv += r.object + "," + std::to_string(r.images) + "," + fixed(r.stats.mean, 4) + "," + fixed(r.stats.median, 4) +
               "," + fixed(r.stats.under10, 4) + "," + fixed(r.stats.under20, 4) + "," + fixed(r.stats.under30, 4) + "," +
               std::to_string(r.stats.pixels) + ",\"" + r.protocol + "\"\n";
        nlohmann::json o = ps::toJson(r.stats);
        o["object"] = r.object;
        o["images"] = r.images;
        o["protocol"] = r.protocol;
        o["seconds"] = r.seconds;
        j["objects"].push_back(o);
      }
      csv += "mean,," + fixed(mean.stats.mean, 4) + "," + fixed(mean.stats.median, 4) + "," + fixed(mean.stats.under10, 4) +
             "," + fixed(mean.stats.under20, 4) + "," + fixed(mean.stats.under30, 4) + "," + std::to_string(mean.stats.pixels) + ",\n";
      j["mean"] = ps::toJson(mean.stats);
      const fs::path out(output);
      if (fs::exists(out) && !fs::is_directory(out)) throw Error(output + ": exists and is not a folder");
      fs::create_directories(out);
      writeFileAtomically(out / "eval.csv", csv);
      writeFileAtomically(out / "eval.json", j.dump(2) + "\n");
    }
    return 0;
  });
}
