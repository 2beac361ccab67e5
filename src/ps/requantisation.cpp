#include "clps/ps/requantisation.hpp"

#include <algorithm>
#include <cmath>
#include <cstdlib>

#include "clps/runtime/error.hpp"

namespace clps::ps {

namespace {

[[noreturn]] void bad(const std::string& spec, const std::string& why) {
  throw Error("--requantise '" + spec + "': " + why + " (expected BITS or BITS:EXPOSURE, e.g. 8 or 8:0.3; BITS 8 or 16)");
}

}  // namespace

float Requantisation::apply(float v) const {
  if (!active()) return v;
  const double levels = std::ldexp(1.0, bits) - 1;
  const double level = std::round(std::clamp(double(v) * exposure, 0.0, 1.0) * levels);
  // level x (1 / levels) in single precision: the value the loader reads from a file of that
  // depth (OpenCV's scaled conversion), so that an export reads as its files would.
  return static_cast<float>(level) * static_cast<float>(1.0 / levels);
}

Requantisation parseRequantisation(const std::string& spec) {
  Requantisation r;
  r.spec = spec;
  if (spec == "none") return r;
  const size_t colon = spec.find(':');
  const std::string bits = spec.substr(0, colon);
  if (bits == "8") r.bits = 8;
  else if (bits == "16") r.bits = 16;
  else bad(spec, "BITS must be 8 or 16");
  if (colon == std::string::npos) return r;
  const std::string exposure = spec.substr(colon + 1);
  char* end = nullptr;
  r.exposure = exposure.empty() ? 0 : std::strtod(exposure.c_str(), &end);
  if (exposure.empty() || end != exposure.c_str() + exposure.size() || !std::isfinite(r.exposure) || r.exposure <= 0)
    bad(spec, "EXPOSURE must be a positive number");
  return r;
}

}  // namespace clps::ps
