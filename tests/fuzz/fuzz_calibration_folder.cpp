// libFuzzer target: a calibration folder's filenames.txt (clps-calibrate). The input is the file's
// text. listImageFolder must return the names it lists (none empty) or throw clps::Error; the
// lights file written for those names must read back as the same names (or the names be refused
// with InputError before anything is written); and calibrating the folder, which holds no
// images, must fail with clps::Error, never crash or hang.
#include <unistd.h>

#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

#include "clps/ps/dataset_io.hpp"
#include "clps/ps/light_calibration.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* bytes, size_t size) {
  const std::string text(reinterpret_cast<const char*>(bytes), size);
  static const std::filesystem::path dir =
      std::filesystem::temp_directory_path() / ("clps-fuzz-calibration-" + std::to_string(getpid()));
  std::filesystem::create_directories(dir);
  std::ofstream(dir / "filenames.txt", std::ios::binary | std::ios::trunc) << text;
  std::vector<std::string> names;
  try {
    names = clps::ps::listImageFolder(dir);
  } catch (const clps::Error&) {
    return 0;
  }
  if (names.empty()) std::abort();
  for (const auto& n : names)
    if (n.empty()) std::abort();
  clps::ps::LightCalibration cal;
  cal.lights.resize(names.size());
  for (auto& L : cal.lights) L.direction = {0, 0, 1};
  try {
    const std::string lights = clps::ps::genericLightsText(cal, names, "lights.txt");
    if (clps::ps::parseGenericLights(lights, "lights.txt").files != names) std::abort();
  } catch (const clps::ps::InputError&) {
  }
  try {
    clps::ps::CalibrationInput in;
    in.chromeFolder = dir;
    clps::ps::calibrateLights(in);
    std::abort();  // there are no images: calibrating cannot succeed
  } catch (const clps::Error&) {
  }
  return 0;
}
