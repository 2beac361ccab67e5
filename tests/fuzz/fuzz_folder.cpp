// libFuzzer target: the DiLiGenT folder parser. The input is split at the first two NUL bytes into
// filenames.txt, light_directions.txt and light_intensities.txt; parseDiligentLights must either
// return consistent lists (one direction and intensity per file name, all checked) or throw
// clps::ps::InputError. When they parse, the same three texts go through loadFolder from a real
// folder on disk (no images: it must fail cleanly with InputError, never crash or hang).
#include <unistd.h>

#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

#include "clps/ps/dataset_io.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* bytes, size_t size) {
  const std::string all(reinterpret_cast<const char*>(bytes), size);
  const size_t a = all.find('\0');
  const size_t b = a == std::string::npos ? std::string::npos : all.find('\0', a + 1);
  const std::string names = all.substr(0, a);
  const std::string dirs = a == std::string::npos ? std::string() : all.substr(a + 1, b == std::string::npos ? std::string::npos : b - a - 1);
  const std::string ints = b == std::string::npos ? std::string() : all.substr(b + 1);
  try {
    const auto d = clps::ps::parseDiligentLights(names, dirs, ints, "obj");
    if (d.files.empty() || d.directions.size() != 3 * d.files.size() || d.intensities.size() != 3 * d.files.size()) std::abort();
    for (size_t j = 0; j < d.files.size(); ++j)
      if (!(d.directions[3 * j + 2] > 0) || !(d.intensities[3 * j] > 0)) std::abort();
  } catch (const clps::ps::InputError&) {
    return 0;
  }
  static const std::filesystem::path dir =
      std::filesystem::temp_directory_path() / ("clps-fuzz-folder-" + std::to_string(getpid()));
  std::filesystem::create_directories(dir);
  std::ofstream(dir / "filenames.txt", std::ios::binary) << names;
  std::ofstream(dir / "light_directions.txt", std::ios::binary) << dirs;
  std::ofstream(dir / "light_intensities.txt", std::ios::binary) << ints;
  try {
    clps::ps::LoadOptions o;
    o.progress = false;
    o.threads = 1;
    clps::ps::loadFolder(dir, o);
    std::abort();  // there are no images: loading cannot succeed
  } catch (const clps::ps::InputError&) {
  }
  return 0;
}
