// clps-infer: normals of one object (a DiLiGenT-layout or generic-layout folder, docs/inputs.md)
// by the chosen method; writes the normal map as 8- and 16-bit PNG and float .npy, and with ground
// truth the angular-error map and statistics (JSON and one line on stdout), and with --analysis the
// error analysis (analysis.json, analysis.md, the tables on stdout). --light-subset picks the lights
// used; --requantise simulates a darker or 8-bit export of the images. Every output file is built
// in memory after the whole input has been read and checked, then all are written in one step
// (writeOutputFiles).
#include <filesystem>
#include <iostream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "clps/cli/app.hpp"
#include "clps/cli/protocol_options.hpp"
#include "clps/ps/dataset_io.hpp"
#include "clps/ps/error_analysis.hpp"
#include "clps/ps/evaluation.hpp"
#include "clps/ps/outputs.hpp"
#include "clps/ps/report.hpp"
#include "clps/ps/surface_outputs.hpp"
#include "clps/util/atomic_file.hpp"
#include "ps_methods.hpp"
#include "surface_options.hpp"

namespace fs = std::filesystem;
using namespace clps;

int main(int argc, char** argv) {
  CLI::App app{"Estimate the surface normals of one object from its images under known lights"};
  std::string input, output;
  cli::MethodOptions method;
  ps::LoadOptions load;
  bool noTruth = false, analysis = false, depth = false, mesh = false;
  cli::SurfaceOptions surface;
  double errorMax = 45.0;
  std::string subsetSpec = "all", requantiseSpec = "none", reportDir, referenceCsv;
  app.add_option("input", input, "object folder (DiLiGenT layout or generic layout, docs/inputs.md)")->required();
  app.add_option("-o,--output", output,
                 "output folder (created; this tool's earlier outputs in it are replaced or, when this run does not "
                 "produce them, removed)")
      ->required();
  cli::addMethodOptions(app, method);
  cli::addDeviceOption(app, method.device);
  cli::addConvOption(app);
  app.add_option("--drop-first", load.dropFirst, "drop the first N images (DiLiGenT bear: 20)")->check(cli::integerAtLeast(0));
  app.add_option("--drop", load.dropImages, "drop these images (1-based positions, comma-separated)")->delimiter(',');
  app.add_flag("--flip-gt-y", load.flipNormalsY, "negate the ground truth's y component (vertical axis)");
  app.add_flag("--no-gt", noTruth, "ignore Normal_gt.mat even when present");
  cli::addLightSubsetOption(app, subsetSpec);
  cli::addRequantiseOption(app, requantiseSpec);
  app.add_flag("--analysis", analysis,
               "error analysis by brightest grey level, brightness decile, normal tilt and dark lights "
               "(analysis.json, analysis.md; needs ground truth)");
  app.add_option("--error-max", errorMax, "degrees at the top of the error map's colour scale")
      ->capture_default_str()->check(cli::positiveNumber());
  app.add_flag("--depth", depth, "integrate the normals: depth.npy, depth16.png, depth_shaded.png, depth.json (docs/integration.md)");
  app.add_flag("--mesh", mesh, "also the mesh: mesh.ply with vertex normals and albedo colours (implies --depth)");
  cli::addSurfaceOptions(app, surface);
  app.add_option("--report", reportDir, "folder for the HTML report of this object: index.html and its PNG files (docs/report.md)");
  app.add_option("--reference", referenceCsv, "--report: reference figures for its summary table, a CSV file (docs/report.md)");
  removeTemporariesOnSignal();
  return cli::run(app, argc, argv, [&] {
    const ps::IntegrationOptions integration = cli::integrationOptions(surface);
    const cli::Method& m = cli::findMethod(method.method);  // before any work: a typo fails fast
    if (cli::variantCount(method) != 1)
      throw clps::Error("clps-infer takes one --k-test value (clps-eval evaluates several in one pass)");
    const ps::LightSubset subset = ps::parseLightSubset(subsetSpec);
    load.requantisation = ps::parseRequantisation(requantiseSpec);
    if (analysis && noTruth) throw clps::Error("--analysis needs the ground truth; it cannot go with --no-gt");
    if (!referenceCsv.empty() && reportDir.empty()) throw clps::Error("--reference " + referenceCsv + ": goes with --report DIR");
    if (!reportDir.empty() && paths::exists(reportDir) && !paths::isFolder(reportDir))
      throw clps::Error(reportDir + ": exists and is not a folder");
    ps::ReportOptions reportOptions;
    reportOptions.errorMax = errorMax;
    if (!referenceCsv.empty()) {
      reportOptions.reference = ps::readReferenceCsv(referenceCsv);
      reportOptions.referenceSource = fs::path(referenceCsv).filename().string();
    }
    cli::prepareMethod(method);  // the model and device, before the inputs
    load.loadNormals = !noTruth;
    load.keepRawImages = analysis;
    const ps::PhotometricData data = ps::applyLightSubset(ps::loadFolder(input, load), subset);
    for (const auto& w : data.warnings) std::cerr << w << "\n";
    if (analysis && !data.hasNormals())
      throw ps::InputError(input + ": --analysis needs the ground truth (Normal_gt.mat), which is missing");
    cli::reportRequantisation(load.requantisation, data);  // applied first, while loading
    cli::reportLightSubset(subset, data);
    std::cerr << data.name << ": " << data.width << " x " << data.height << ", " << data.numLights() << " images, "
              << data.maskedPixels() << " pixels in the mask; method " << m.name << "\n";
    const std::vector<float> normals = m.solve(data, method).front();
    ps::Surface surfaceOut;
    if (depth || mesh) surfaceOut = ps::integrateNormals(normals, data.mask, data.width, data.height, integration);

    // Every output, the surface's (--depth, --mesh) too, is built in memory first (a failure, e.g.
    // in the JSON, writes nothing), then written in one step; outputs of an earlier run that this
    // one does not produce (error.png and stats.json after --no-gt) are removed, so the folder
    // never mixes two runs.
    std::vector<OutputFile> files = {
        {"normal.png", ps::encodeNormalPng(normals, data.mask, data.width, data.height, 8)},
        {"normal16.png", ps::encodeNormalPng(normals, data.mask, data.width, data.height, 16)},
        {"normal.npy", ps::encodeNpy(normals, {static_cast<size_t>(data.height), static_cast<size_t>(data.width), 3})}};
    std::vector<std::string> stale;
    if (!depth && !mesh) stale = {"depth.npy", "depth16.png", "depth_shaded.png", "depth.json"};
    if (!mesh) stale.push_back("mesh.ply");
    std::string line, tables;
    std::vector<ps::MethodResult> results;
    if (data.hasNormals()) {
      const auto errors = ps::angularErrorMap(normals, data.normals, data.mask);
      const ps::ErrorStats stats = ps::errorStats(errors);
      if (!reportDir.empty()) results.push_back({cli::methodLabel(method), normals, errors, stats});
      nlohmann::json j;
      j["object"] = data.name;
      j["input"] = input;
      j["method"] = m.name;
      cli::describeMethod(method, j);
      j["images"] = data.numLights();
      j["drop_first"] = load.dropFirst;
      j["dropped"] = load.dropImages;
      j["flip_gt_y"] = load.flipNormalsY;
      cli::describeLightSubset(subset, data, j);
      cli::describeRequantisation(load.requantisation, j);
      j["stats"] = ps::toJson(stats);
      files.push_back({"error.png", ps::encodeErrorMapPng(errors, data.width, data.height, errorMax)});
      files.push_back({"stats.json", cli::dumpJson(j)});
      line = ps::humanLine(data.name + " (" + m.name + ")", stats);
      if (analysis) {
        const ps::ErrorAnalysis a = ps::analyseErrors(data, errors);
        j.erase("stats");
        j["analysis"] = ps::toJson(a);
        files.push_back({"analysis.json", cli::dumpJson(j)});
        tables = ps::toMarkdown(a, data.name + ", " + cli::methodLabel(method) + ", lights " + subset.spec);
        files.push_back({"analysis.md", tables});
      } else {
        for (const char* name : {"analysis.json", "analysis.md"}) stale.push_back(name);
      }
    } else {
      for (const char* name : {"error.png", "stats.json", "analysis.json", "analysis.md"}) stale.push_back(name);
      line = data.name + " (" + m.name + "): no ground truth; normals written to " + output;
      if (!reportDir.empty()) results.push_back({cli::methodLabel(method), normals, {}, {}});
    }
    if (depth || mesh)
      for (auto& f : ps::encodeSurfaceFiles(surfaceOut, integration, normals,
                                            mesh ? ps::albedoFromNormals(data, normals) : std::vector<float>{}, mesh,
                                            surface.shadedYaw)
                         .files)
        files.push_back(std::move(f));
    writeOutputFiles(output, files, stale);
    if (!reportDir.empty()) {
      reportOptions.title = "clps-infer: " + data.name;
      reportOptions.description = "input " + input + "; " + std::to_string(data.numLights()) + " images";
      ps::EvaluationReport html(reportOptions);
      html.addObject(data, results);
      html.write(reportDir);
      std::cerr << "report: " << (fs::path(reportDir) / "index.html").string() << "\n";
    }
    std::cout << line << std::endl;
    if (!tables.empty()) std::cout << "\n" << tables << std::flush;
    return 0;
  });
}
