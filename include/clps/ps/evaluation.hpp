// Angular error against ground truth, the way the field reports it (docs/method.md):
// per pixel the angle in degrees between the estimated and the true normal, over the pixels inside
// the mask that have a ground-truth normal (non-zero); mean, median, fraction under 10/20/30 deg.
#pragma once

#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace clps::ps {

// [height][width] degrees; negative (-1) where the pixel is not evaluated. An estimate of zero
// length (no answer) counts as 90 degrees.
std::vector<float> angularErrorMap(const std::vector<float>& normals, const std::vector<float>& truth,
                                   const std::vector<uint8_t>& mask);

struct ErrorStats {
  size_t pixels = 0;
  double mean = 0, median = 0;
  double under10 = 0, under20 = 0, under30 = 0;  // fractions in [0, 1]
};
ErrorStats errorStats(const std::vector<float>& errorMap);

nlohmann::json toJson(const ErrorStats& s);
// "ballPNG: mean 4.10 deg, median 3.21 deg, <10: 95.1 %, <20: ..., <30: ... (15791 pixels)"
std::string humanLine(const std::string& name, const ErrorStats& s);

}  // namespace clps::ps
