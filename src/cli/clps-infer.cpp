// clps-infer: normals of one object (a DiLiGenT-layout or generic-layout folder, docs/inputs.md)
// by the chosen method; writes the normal map as 8- and 16-bit PNG and float .npy, and with ground
// truth the angular-error map and statistics (JSON and one line on stdout). Every output file is
// written atomically, and only after the whole input has been read and checked.
#include <filesystem>
#include <iostream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "clps/cli/app.hpp"
#include "clps/ps/dataset_io.hpp"
#include "clps/ps/evaluation.hpp"
#include "clps/ps/outputs.hpp"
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
  bool noTruth = false, depth = false, mesh = false;
  cli::SurfaceOptions surface;
  double errorMax = 45.0;
  app.add_option("input", input, "object folder (DiLiGenT layout or generic layout, docs/inputs.md)")->required();
  app.add_option("-o,--output", output, "output folder (created; existing files of the same names are replaced)")->required();
  cli::addMethodOptions(app, method);
  cli::addDeviceOption(app, method.device);
  app.add_option("--drop-first", load.dropFirst, "drop the first N images (DiLiGenT bear: 20)")->check(CLI::NonNegativeNumber);
  app.add_option("--drop", load.dropImages, "drop these images (1-based positions, comma-separated)")->delimiter(',');
  app.add_flag("--flip-gt-y", load.flipNormalsY, "negate the ground truth's y component (vertical axis)");
  app.add_flag("--no-gt", noTruth, "ignore Normal_gt.mat even when present");
  app.add_option("--error-max", errorMax, "degrees at the top of the error map's colour scale")
      ->capture_default_str()->check(CLI::PositiveNumber);
  app.add_flag("--depth", depth, "integrate the normals: depth.npy, depth16.png, depth_shaded.png, depth.json (docs/integration.md)");
  app.add_flag("--mesh", mesh, "also the mesh: mesh.ply with vertex normals and albedo colours (implies --depth)");
  cli::addSurfaceOptions(app, surface);
  return cli::run(app, argc, argv, [&] {
    const ps::IntegrationOptions integration = cli::integrationOptions(surface);
    const cli::Method& m = cli::findMethod(method.method);  // before any work: a typo fails fast
    if (cli::variantCount(method) != 1)
      throw clps::Error("clps-infer takes one --k-test value (clps-eval evaluates several in one pass)");
    cli::prepareMethod(method);  // the model and device, before the inputs
    load.loadNormals = !noTruth;
    const ps::PhotometricData data = ps::loadFolder(input, load);
    for (const auto& w : data.warnings) std::cerr << w << "\n";
    std::cerr << data.name << ": " << data.width << " x " << data.height << ", " << data.numLights() << " images, "
              << data.maskedPixels() << " pixels in the mask; method " << m.name << "\n";
    const std::vector<float> normals = m.solve(data, method).front();
    ps::Surface surfaceOut;
    if (depth || mesh) surfaceOut = ps::integrateNormals(normals, data.mask, data.width, data.height, integration);

    const fs::path out(output);
    if (fs::exists(out) && !fs::is_directory(out)) throw Error(output + ": exists and is not a folder");
    fs::create_directories(out);
    ps::writeNormalPng(out / "normal.png", normals, data.mask, data.width, data.height, 8);
    ps::writeNormalPng(out / "normal16.png", normals, data.mask, data.width, data.height, 16);
    ps::writeNpy(out / "normal.npy", normals, {static_cast<size_t>(data.height), static_cast<size_t>(data.width), 3});
    if (depth || mesh)
      ps::writeSurfaceFiles(out, surfaceOut, integration, normals, mesh ? ps::albedoFromNormals(data, normals) : std::vector<float>{},
                            mesh, surface.shadedYaw);
    if (data.hasNormals()) {
      const auto errors = ps::angularErrorMap(normals, data.normals, data.mask);
      const ps::ErrorStats stats = ps::errorStats(errors);
      ps::writeErrorMapPng(out / "error.png", errors, data.width, data.height, errorMax);
      nlohmann::json j;
      j["object"] = data.name;
      j["input"] = input;
      j["method"] = m.name;
      cli::describeMethod(method, j);
      j["images"] = data.numLights();
      j["drop_first"] = load.dropFirst;
      j["dropped"] = load.dropImages;
      j["flip_gt_y"] = load.flipNormalsY;
      j["stats"] = ps::toJson(stats);
      writeFileAtomically(out / "stats.json", j.dump(2) + "\n");
      std::cout << ps::humanLine(data.name + " (" + m.name + ")", stats) << std::endl;
    } else {
      std::cout << data.name << " (" << m.name << "): no ground truth; normals written to " << out.string() << std::endl;
    }
    return 0;
  });
}
