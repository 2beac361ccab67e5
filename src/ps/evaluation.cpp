#include "clps/ps/evaluation.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "clps/runtime/error.hpp"

namespace clps::ps {

std::vector<float> angularErrorMap(const std::vector<float>& normals, const std::vector<float>& truth,
                                   const std::vector<uint8_t>& mask) {
  if (normals.size() != truth.size() || normals.size() != 3 * mask.size())
    throw Error("angularErrorMap: the estimate, the ground truth and the mask differ in size");
  std::vector<float> err(mask.size(), -1.0f);
  for (size_t p = 0; p < mask.size(); ++p) {
    if (!mask[p]) continue;
    const float* g = &truth[3 * p];
    const float* e = &normals[3 * p];
    const double gl = std::sqrt(double(g[0]) * g[0] + double(g[1]) * g[1] + double(g[2]) * g[2]);
    if (!(gl > 0.5)) continue;  // no ground truth at this pixel
    const double el = std::sqrt(double(e[0]) * e[0] + double(e[1]) * e[1] + double(e[2]) * e[2]);
    if (!(el > 0)) {
      err[p] = 90.0f;
      continue;
    }
    const double dot = (double(g[0]) * e[0] + double(g[1]) * e[1] + double(g[2]) * e[2]) / (gl * el);
    err[p] = static_cast<float>(std::acos(std::clamp(dot, -1.0, 1.0)) * 180.0 / M_PI);
  }
  return err;
}

ErrorStats errorStats(const std::vector<float>& errorMap) {
  std::vector<double> v;
  for (float e : errorMap)
    if (e >= 0) v.push_back(e);
  ErrorStats s;
  s.pixels = v.size();
  if (v.empty()) return s;
  double sum = 0;
  size_t u10 = 0, u20 = 0, u30 = 0;
  for (double e : v) {
    sum += e;
    u10 += e < 10, u20 += e < 20, u30 += e < 30;
  }
  s.mean = sum / v.size();
  std::sort(v.begin(), v.end());
  s.median = v.size() % 2 ? v[v.size() / 2] : 0.5 * (v[v.size() / 2 - 1] + v[v.size() / 2]);
  s.under10 = double(u10) / v.size();
  s.under20 = double(u20) / v.size();
  s.under30 = double(u30) / v.size();
  return s;
}

nlohmann::json toJson(const ErrorStats& s) {
  return {{"pixels", s.pixels},         {"mean_deg", s.mean},        {"median_deg", s.median},
          {"under_10deg", s.under10},   {"under_20deg", s.under20},  {"under_30deg", s.under30}};
}

std::string humanLine(const std::string& name, const ErrorStats& s) {
  char buf[256];
  std::snprintf(buf, sizeof buf, "%s: mean %.2f deg, median %.2f deg, <10: %.1f %%, <20: %.1f %%, <30: %.1f %% (%zu pixels)",
                name.c_str(), s.mean, s.median, 100 * s.under10, 100 * s.under20, 100 * s.under30, s.pixels);
  return buf;
}

}  // namespace clps::ps
