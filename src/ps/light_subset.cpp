#include "clps/ps/light_subset.hpp"

#include <algorithm>
#include <cctype>
#include <limits>

#include "clps/ps/dataset_io.hpp"
#include "clps/runtime/error.hpp"

namespace clps::ps {

namespace {

constexpr int kMinLights = 3;  // least squares needs three directions

[[noreturn]] void bad(const std::string& spec, const std::string& why) {
  throw Error("--light-subset '" + spec + "': " + why +
              " (expected even:N, first:N, all, or a list of image numbers such as 1,5,9)");
}

// A positive decimal integer, digits only; -1 when `s` is not one.
int parseCount(const std::string& s) {
  if (s.empty() || s.size() > 9 || !std::all_of(s.begin(), s.end(), [](unsigned char c) { return std::isdigit(c); }))
    return -1;
  return std::stoi(s);
}

}  // namespace

LightSubset parseLightSubset(const std::string& spec) {
  LightSubset s;
  s.spec = spec;
  if (spec == "all") return s;
  const size_t colon = spec.find(':');
  if (colon != std::string::npos) {
    const std::string kind = spec.substr(0, colon);
    if (kind == "even") s.kind = LightSubset::Kind::Even;
    else if (kind == "first") s.kind = LightSubset::Kind::First;
    else bad(spec, "unknown kind '" + kind + "'");
    s.count = parseCount(spec.substr(colon + 1));
    if (s.count < 0) bad(spec, "N must be a whole number");
    if (s.count < kMinLights) bad(spec, "at least " + std::to_string(kMinLights) + " lights are needed");
    return s;
  }
  s.kind = LightSubset::Kind::List;
  size_t start = 0;
  while (true) {
    const size_t comma = spec.find(',', start);
    const std::string item = spec.substr(start, comma == std::string::npos ? std::string::npos : comma - start);
    const int n = parseCount(item);
    if (n < 0) bad(spec, "'" + item + "' is not an image number");
    if (n < 1) bad(spec, "image numbers start at 1");
    s.numbers.push_back(n);
    if (comma == std::string::npos) break;
    start = comma + 1;
  }
  std::sort(s.numbers.begin(), s.numbers.end());
  const auto dup = std::adjacent_find(s.numbers.begin(), s.numbers.end());
  if (dup != s.numbers.end()) bad(spec, "image " + std::to_string(*dup) + " is listed twice");
  if (s.numbers.size() < static_cast<size_t>(kMinLights))
    bad(spec, "at least " + std::to_string(kMinLights) + " lights are needed");
  return s;
}

std::vector<int> evenlySpreadLights(const std::vector<float>& lights, int n) {
  const int count = static_cast<int>(lights.size() / 3);
  if (n < 1 || n > count) throw Error("evenlySpreadLights: " + std::to_string(n) + " of " + std::to_string(count) + " lights");
  auto dot = [&](int a, int b) {
    return double(lights[3 * a]) * lights[3 * b] + double(lights[3 * a + 1]) * lights[3 * b + 1] +
           double(lights[3 * a + 2]) * lights[3 * b + 2];
  };
  int first = 0;
  for (int j = 1; j < count; ++j)
    if (lights[3 * j + 2] > lights[3 * first + 2]) first = j;
  std::vector<int> chosen{first};
  // Per light, the cosine of its smallest angle to the chosen ones: the next pick minimises it.
  std::vector<double> nearest(count, -std::numeric_limits<double>::infinity());
  std::vector<bool> taken(count, false);
  for (int last = first; static_cast<int>(chosen.size()) < n;) {
    taken[last] = true;
    int next = -1;
    for (int j = 0; j < count; ++j) {
      if (taken[j]) continue;
      nearest[j] = std::max(nearest[j], dot(j, last));
      if (next < 0 || nearest[j] < nearest[next]) next = j;
    }
    chosen.push_back(next);
    last = next;
  }
  std::sort(chosen.begin(), chosen.end());
  return chosen;
}

std::vector<int> chooseLights(const LightSubset& s, const PhotometricData& data) {
  const int count = data.numLights();
  std::vector<int> out;
  switch (s.kind) {
    case LightSubset::Kind::All:
      for (int j = 0; j < count; ++j) out.push_back(j);
      return out;
    case LightSubset::Kind::Even:
    case LightSubset::Kind::First:
      if (s.count > count)
        throw InputError(data.name + ": --light-subset " + s.spec + " asks for " + std::to_string(s.count) +
                         " lights; " + std::to_string(count) + " are loaded");
      if (s.kind == LightSubset::Kind::Even) return evenlySpreadLights(data.lights, s.count);
      for (int j = 0; j < s.count; ++j) out.push_back(j);
      return out;
    case LightSubset::Kind::List:
      for (int number : s.numbers) {
        int found = -1;
        for (int j = 0; j < count && found < 0; ++j)
          if ((data.imageNumbers.empty() ? j + 1 : data.imageNumbers[j]) == number) found = j;
        if (found < 0)
          throw InputError(data.name + ": --light-subset: image " + std::to_string(number) +
                           " is not loaded (beyond the folder's images, or dropped by the protocol or --drop)");
        out.push_back(found);
      }
      std::sort(out.begin(), out.end());
      return out;
  }
  return out;
}

PhotometricData selectLights(const PhotometricData& data, const std::vector<int>& indices) {
  PhotometricData out;
  out.width = data.width;
  out.height = data.height;
  out.mask = data.mask;
  out.normals = data.normals;
  out.bitDepth = data.bitDepth;
  out.name = data.name;
  out.warnings = data.warnings;
  const size_t px = data.pixels();
  for (int j : indices) {
    if (j < 0 || j >= data.numLights()) throw Error("selectLights: light " + std::to_string(j) + " out of range");
    out.images.insert(out.images.end(), data.images.begin() + j * px, data.images.begin() + (j + 1) * px);
    if (!data.rawImages.empty())
      out.rawImages.insert(out.rawImages.end(), data.rawImages.begin() + j * px, data.rawImages.begin() + (j + 1) * px);
    out.lights.insert(out.lights.end(), data.lights.begin() + 3 * j, data.lights.begin() + 3 * j + 3);
    if (!data.imageFiles.empty()) out.imageFiles.push_back(data.imageFiles[j]);
    out.imageNumbers.push_back(data.imageNumbers.empty() ? j + 1 : data.imageNumbers[j]);
  }
  out.checkConsistent();
  return out;
}

PhotometricData applyLightSubset(PhotometricData data, const LightSubset& s) {
  if (s.kind == LightSubset::Kind::All) return data;
  return selectLights(data, chooseLights(s, data));
}

}  // namespace clps::ps
