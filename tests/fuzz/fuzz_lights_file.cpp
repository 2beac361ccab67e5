// libFuzzer target: the light-file parsers (DiLiGenT light_directions.txt / light_intensities.txt
// rows and the generic layout's lights.txt) on arbitrary bytes. They must either return checked
// values (finite, unit directions with z > 0, positive intensities) or throw clps::ps::InputError.
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <string>

#include "clps/ps/dataset_io.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* bytes, size_t size) {
  const std::string text(reinterpret_cast<const char*>(bytes), size);
  try {
    const auto rows = clps::ps::parseNumberRows(text, "light_directions.txt", 3);
    for (float v : rows)
      if (!std::isfinite(v)) std::abort();
  } catch (const clps::ps::InputError&) {
  }
  try {
    const auto g = clps::ps::parseGenericLights(text, "lights.txt");
    if (g.files.size() * 3 != g.directions.size() || g.directions.size() != g.intensities.size()) std::abort();
    for (size_t j = 0; j < g.files.size(); ++j) {
      const float* d = &g.directions[3 * j];
      const double len = std::sqrt(double(d[0]) * d[0] + double(d[1]) * d[1] + double(d[2]) * d[2]);
      if (!(std::fabs(len - 1) < 1e-4) || !(d[2] > 0) || g.files[j].empty()) std::abort();
      for (int k = 0; k < 3; ++k)
        if (!(g.intensities[3 * j + k] > 0) || !std::isfinite(g.intensities[3 * j + k])) std::abort();
    }
  } catch (const clps::ps::InputError&) {
  }
  return 0;
}
