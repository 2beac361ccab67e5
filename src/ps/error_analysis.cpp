#include "clps/ps/error_analysis.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <numeric>

#include "clps/runtime/error.hpp"

namespace clps::ps {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

std::string number(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", v);
  return buf;
}

std::string fixed(double v, int digits) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.*f", digits, v);
  return buf;
}

// One table of fixed bins [edges[i], edges[i+1]); the last bin is open above.
ErrorTable binned(const std::string& key, const std::string& title, const std::string& unit, std::vector<double> edges,
                  const std::string& suffix, const std::vector<double>& values, const std::vector<float>& errors) {
  ErrorTable t{key, title, unit, {}};
  edges.push_back(kInf);
  std::vector<std::vector<float>> members(edges.size() - 1);
  for (size_t i = 0; i < values.size(); ++i) {
    const size_t b = std::upper_bound(edges.begin() + 1, edges.end() - 1, values[i]) - (edges.begin() + 1);
    members[std::min(b, members.size() - 1)].push_back(errors[i]);
  }
  for (size_t b = 0; b < members.size(); ++b) {
    const bool last = b + 1 == members.size();
    const std::string label = last ? number(edges[b]) + suffix + "+" : number(edges[b]) + "-" + number(edges[b + 1]) + suffix;
    t.bins.push_back({label, edges[b], edges[b + 1], errorStats(members[b]), 0});
  }
  return t;
}

}  // namespace

double nativeLevelsPer8Bit(int bitDepth) {
  if (bitDepth == 8) return 1;
  if (bitDepth == 16) return 65535.0 / 255.0;
  return 0;
}

ErrorAnalysis analyseErrors(const PhotometricData& data, const std::vector<float>& errorMap, double darkFraction) {
  if (data.rawImages.empty()) throw Error(data.name + ": error analysis needs the raw images (LoadOptions::keepRawImages)");
  if (!data.hasNormals()) throw Error(data.name + ": error analysis needs ground-truth normals");
  if (errorMap.size() != data.pixels()) throw Error(data.name + ": error map size differs from the images");
  const size_t px = data.pixels();
  const int L = data.numLights();
  ErrorAnalysis a;
  a.bitDepth = data.bitDepth;
  a.lights = L;
  a.darkFraction = darkFraction;

  // Levels are 8-bit equivalents of the raw grey values (fractions of full scale x 255).
  std::vector<float> brightest(px, 0.0f);
  for (int j = 0; j < L; ++j) {
    const float* raw = &data.rawImages[static_cast<size_t>(j) * px];
    for (size_t p = 0; p < px; ++p) brightest[p] = std::max(brightest[p], raw[p] * 255.0f);
  }
  for (size_t p = 0; p < px; ++p)
    if (data.mask[p]) a.objectBrightest = std::max(a.objectBrightest, double(brightest[p]));
  a.darkLevel = a.objectBrightest * darkFraction;
  std::vector<int> darkLights(px, 0);
  for (int j = 0; j < L; ++j) {
    const float* raw = &data.rawImages[static_cast<size_t>(j) * px];
    for (size_t p = 0; p < px; ++p) darkLights[p] += raw[p] * 255.0 < a.darkLevel;
  }

  // The scored pixels, in row-major order.
  std::vector<float> errors;
  std::vector<double> level, tilt, dark;
  for (size_t p = 0; p < px; ++p) {
    if (!(errorMap[p] >= 0)) continue;
    const float* n = &data.normals[3 * p];
    const double len = std::sqrt(double(n[0]) * n[0] + double(n[1]) * n[1] + double(n[2]) * n[2]);
    errors.push_back(errorMap[p]);
    level.push_back(brightest[p]);
    tilt.push_back(std::acos(std::clamp(n[2] / len, -1.0, 1.0)) * 180.0 / M_PI);
    dark.push_back(100.0 * darkLights[p] / L);
  }
  a.all = errorStats(errors);

  a.tables.push_back(binned("brightest_level", "brightest grey level over the lights", "8-bit-equivalent level",
                            {0, 5, 10, 20, 50, 100}, "", level, errors));
  ErrorTable deciles{"brightness_decile", "brightness decile, by brightest level", "8-bit-equivalent level", {}};
  std::vector<size_t> order(errors.size());
  std::iota(order.begin(), order.end(), size_t{0});
  std::stable_sort(order.begin(), order.end(), [&](size_t x, size_t y) { return level[x] < level[y]; });
  for (size_t d = 0; d < 10 && !order.empty(); ++d) {
    const size_t begin = d * order.size() / 10, end = (d + 1) * order.size() / 10;
    std::vector<float> e;
    for (size_t i = begin; i < end; ++i) e.push_back(errors[order[i]]);
    const double lo = begin < end ? level[order[begin]] : 0, hi = begin < end ? level[order[end - 1]] : 0;
    const std::string label = std::to_string(d + 1) + (d == 0 ? " (darkest)" : d == 9 ? " (brightest)" : "");
    deciles.bins.push_back({label, lo, hi, errorStats(e), 0});
  }
  a.tables.push_back(deciles);
  a.tables.push_back(binned("tilt", "ground-truth tilt (angle to the view axis)", "degrees", {0, 20, 40, 60, 75}, "", tilt,
                            errors));
  a.tables.back().bins.back().label = "75-90";
  a.tables.push_back(binned("dark_lights", "lights in which the pixel is dark", "percent of the lights",
                            {0, 10, 25, 50, 75}, "%", dark, errors));
  a.tables.back().bins.back().label = "75-100%";
  for (auto& t : a.tables)
    for (auto& b : t.bins) b.shareOfMean = a.all.pixels ? b.stats.mean * b.stats.pixels / a.all.pixels : 0;
  return a;
}

nlohmann::json toJson(const ErrorAnalysis& a) {
  const double native = nativeLevelsPer8Bit(a.bitDepth);
  auto finite = [](double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr); };
  nlohmann::json j = {{"bit_depth", a.bitDepth},
                      {"lights", a.lights},
                      {"object_brightest_level8", a.objectBrightest},
                      {"dark_fraction", a.darkFraction},
                      {"dark_level8", a.darkLevel},
                      {"all", toJson(a.all)}};
  if (native > 0) j["native_levels_per_level8"] = native;
  for (const auto& t : a.tables) {
    nlohmann::json bins = nlohmann::json::array();
    for (const auto& b : t.bins) {
      nlohmann::json o = toJson(b.stats);
      o["label"] = b.label;
      o["lo"] = finite(b.lo);
      o["hi"] = finite(b.hi);
      o["share_of_mean_deg"] = b.shareOfMean;
      bins.push_back(o);
    }
    j["tables"][t.key] = {{"title", t.title}, {"unit", t.unit}, {"bins", bins}};
  }
  return j;
}

std::string toMarkdown(const ErrorAnalysis& a, const std::string& title) {
  const double native = nativeLevelsPer8Bit(a.bitDepth);
  const bool extra = native > 1;  // 16-bit: the bins' ranges in the file's own levels too
  std::string s = "### " + title + "\n\n";
  s += std::to_string(a.lights) + " lights, " + (a.bitDepth ? std::to_string(a.bitDepth) + "-bit" : "mixed or float") +
       " images; levels are 8-bit equivalents" + (extra ? " (16-bit value / 257)" : "") +
       " of the grey value before the division by the light's intensity. Object's brightest level " +
       fixed(a.objectBrightest, 1) + "; a light is dark for a pixel below " + fixed(a.darkLevel, 2) + " (" +
       number(100 * a.darkFraction) + "% of it). All " + std::to_string(a.all.pixels) + " pixels: mean " +
       fixed(a.all.mean, 2) + ", median " + fixed(a.all.median, 2) + " deg.\n";
  for (const auto& t : a.tables) {
    const bool levels = t.unit == "8-bit-equivalent level";
    s += "\n| " + t.title + (levels ? " (levels)" : "") + (levels && extra ? " | 16-bit levels" : "") +
         " | pixels | % of pixels | mean | median | >= 30 deg | of the mean |\n";
    s += std::string("|---|") + (levels && extra ? "---|" : "") + "---|---|---|---|---|---|\n";
    for (const auto& b : t.bins) {
      std::string range = b.label;
      if (t.key == "brightness_decile") range += ": " + fixed(b.lo, 1) + "-" + fixed(b.hi, 1);
      s += "| " + range;
      if (levels && extra)
        s += " | " + (t.key == "brightness_decile" ? fixed(b.lo * native, 0) + "-" + fixed(b.hi * native, 0)
                      : std::isfinite(b.hi) ? fixed(b.lo * native, 0) + "-" + fixed(b.hi * native, 0)
                                            : fixed(b.lo * native, 0) + "+");
      const double share = a.all.pixels ? 100.0 * b.stats.pixels / a.all.pixels : 0;
      s += " | " + std::to_string(b.stats.pixels) + " | " + fixed(share, 1) + " | " + fixed(b.stats.mean, 2) + " | " +
           fixed(b.stats.median, 2) + " | " + fixed(b.stats.pixels ? 100 * (1 - b.stats.under30) : 0.0, 1) + "% | " + fixed(b.shareOfMean, 2) +
           " |\n";
    }
  }
  return s;
}

}  // namespace clps::ps
