// clps-calibrate: light directions from images of a mirror (chrome) sphere and, when given,
// relative intensities from a matte sphere under the same lights (docs/capture.md). Writes the
// generic layout's lights.txt (docs/inputs.md) naming the object's images, and calibration.json
// (per light: direction, intensity, highlight, uncertainty, matte residual; warnings), both in one
// step. Bad images are errors naming the image (exit 2), and nothing is written then.
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>

#include "clps/cli/app.hpp"
#include "clps/ps/light_calibration.hpp"
#include "clps/util/atomic_file.hpp"
#include "clps/util/paths.hpp"

namespace fs = std::filesystem;
using namespace clps;

int main(int argc, char** argv) {
  CLI::App app{"Calibrate distant lights from a mirror sphere (directions) and a matte sphere (intensities)"};
  ps::CalibrationInput in;
  std::string chrome, matte, chromeMask, matteMask, object, output;
  std::vector<double> principal;
  app.add_option("chrome", chrome, "folder of the mirror-sphere images, one per light (filenames.txt or sorted names)")->required();
  app.add_option("--matte", matte, "folder of the matte-sphere images in the same light order (intensities; default: all 1)");
  app.add_option("--chrome-mask", chromeMask, "mask of the mirror sphere (default: CHROME/mask.png, else detected)");
  app.add_option("--matte-mask", matteMask, "mask of the matte sphere (default: MATTE/mask.png, else detected)");
  app.add_option("--object", object, "the object's folder: lights.txt names its images (same order) and goes there");
  app.add_option("-o,--output", output, "folder for lights.txt and calibration.json (default: --object)");
  app.add_option("--focal", in.camera.focal, "perspective camera: focal length in pixels (default: orthographic)")
      ->check(cli::positiveNumber());
  app.add_option("--principal", principal, "perspective camera: principal point column,row (default: the image centre)")
      ->delimiter(',')->expected(2)->check(cli::finiteNumber());
  return cli::run(app, argc, argv, [&] {
    if (output.empty() && object.empty()) throw Error("give --object OBJECT_FOLDER or -o OUTPUT_FOLDER");
    if (!principal.empty()) {
      if (in.camera.focal <= 0) throw Error("--principal needs --focal (a perspective camera)");
      in.camera.cx = principal[0], in.camera.cy = principal[1];
    }
    const fs::path out = output.empty() ? fs::path(object) : fs::path(output);
    // lights.txt beside DiLiGenT's light files would leave clps-infer two sets of lights.
    if (paths::exists(out / "light_directions.txt"))
      throw Error((out / "light_directions.txt").string() +
                  ": the folder holds DiLiGenT's light files; a lights.txt beside them would be ambiguous (write to "
                  "another -o, or remove them)");
    in.chromeFolder = chrome, in.matteFolder = matte, in.chromeMask = chromeMask, in.matteMask = matteMask;
    const ps::LightCalibration cal = ps::calibrateLights(in);
    // The names lights.txt gives: the object's images, else the chrome images relative to the output.
    std::vector<std::string> names;
    if (!object.empty()) {
      names = ps::listImageFolder(object);
    } else {
      for (const auto& L : cal.lights) {
        std::error_code ec;
        const fs::path name = fs::relative(fs::absolute(in.chromeFolder / L.chromeImage, ec), fs::absolute(out, ec), ec);
        if (ec || name.empty())
          throw Error((in.chromeFolder / L.chromeImage).string() + ": no path relative to " + out.string() +
                      (ec ? " (" + ec.message() + ")" : std::string()));
        names.push_back(name.generic_string());
      }
    }
    for (const auto& w : cal.warnings) std::cerr << "clps-calibrate: warning: " << w << "\n";
    // Both files are built first and written in one step: never a lights.txt without its record.
    writeOutputFiles(out, {{"lights.txt", ps::genericLightsText(cal, names, (out / "lights.txt").string())},
                           {"calibration.json", cli::dumpJson(ps::calibrationJson(cal))}});
    std::printf("%-16s %9s %9s %9s %7s %8s %8s\n", "image", "lx", "ly", "lz", "axis", "intens.", "+-deg");
    for (const auto& L : cal.lights)
      std::printf("%-16s %9.5f %9.5f %9.5f %7.2f %8.4f %8.3f\n", L.chromeImage.c_str(), L.direction[0], L.direction[1],
                  L.direction[2], std::acos(L.direction[2]) * 180 / M_PI,
                  (L.intensity[0] + L.intensity[1] + L.intensity[2]) / 3, L.uncertaintyDeg);
    std::printf("%zu lights written to %s (and calibration.json)\n", cal.lights.size(), (out / "lights.txt").string().c_str());
    return 0;
  });
}
