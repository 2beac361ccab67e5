#include "clps/render/lights.hpp"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <sstream>

#include "clps/ps/dataset_io.hpp"

namespace clps::render {

namespace {
constexpr double kGolden = 2.39996322972865332;  // pi (3 - sqrt 5)

// Turns a unit vector into two tangents.
void tangents(const Vec3& d, Vec3& t1, Vec3& t2) {
  const Vec3 up = std::fabs(d.z) < 0.9f ? Vec3{0, 0, 1} : Vec3{1, 0, 0};
  t1 = up.cross(d).normalized();
  t2 = d.cross(t1);
}
}  // namespace

Vec3 perturbDirection(const Vec3& d, double sigmaDegrees, Rng& rng) {
  if (sigmaDegrees <= 0) return d;
  Vec3 t1, t2;
  tangents(d, t1, t2);
  const double s = sigmaDegrees * M_PI / 180;
  const float a = static_cast<float>(rng.normal() * s), b = static_cast<float>(rng.normal() * s);
  return (d + t1 * a + t2 * b).normalized();
}

std::vector<Vec3> uniformHemisphere(int count, double azimuth, double jitterDegrees, Rng& rng,
                                    double minElevationDegrees) {
  std::vector<Vec3> out;
  out.reserve(count);
  const double minZ = std::sin(minElevationDegrees * M_PI / 180);
  for (int i = 0; i < count; ++i) {
    const double z = 1 - (i + 0.5) / count;  // uniform in z on (0, 1): uniform over the hemisphere
    const double r = std::sqrt(std::max(0.0, 1 - z * z)), phi = azimuth + i * kGolden;
    Vec3 d{static_cast<float>(r * std::cos(phi)), static_cast<float>(r * std::sin(phi)), static_cast<float>(z)};
    d = perturbDirection(d, jitterDegrees, rng);
    if (d.z < minZ) {  // keep it above the horizon: clamp the elevation
      const float rr = std::sqrt(d.x * d.x + d.y * d.y), zz = static_cast<float>(minZ);
      const float k = std::sqrt(1 - zz * zz) / std::max(rr, 1e-6f);
      d = Vec3{d.x * k, d.y * k, zz};
    }
    out.push_back(d);
  }
  return out;
}

std::vector<Vec3> uniformCap(int count, double maxAngleDegrees, double azimuth) {
  std::vector<Vec3> out;
  const double zMin = std::cos(maxAngleDegrees * M_PI / 180);
  for (int i = 0; i < count; ++i) {
    const double z = 1 - (1 - zMin) * (i + 0.5) / count;
    const double r = std::sqrt(std::max(0.0, 1 - z * z)), phi = azimuth + i * kGolden;
    out.push_back(Vec3{static_cast<float>(r * std::cos(phi)), static_cast<float>(r * std::sin(phi)), static_cast<float>(z)});
  }
  return out;
}

std::vector<Vec3> readLightDirections(const std::filesystem::path& path) {
  std::vector<int> lines;
  auto values = ps::parseNumberRows(ps::readTextFile(path), path.string(), 3, &lines);
  std::vector<std::string> warnings;
  ps::checkLightDirections(values, path.string(), warnings, lines);
  std::vector<Vec3> out;
  for (size_t j = 0; j + 2 < values.size(); j += 3) out.push_back(Vec3{values[j], values[j + 1], values[j + 2]});
  if (out.empty()) throw ps::InputError(path.string() + ": no light directions");
  return out;
}

std::vector<std::array<float, 3>> randomIntensities(size_t count, double lo, double hi, bool colour, Rng& rng) {
  std::vector<std::array<float, 3>> out(count);
  for (auto& v : out) {
    const float g = static_cast<float>(rng.uniform(lo, hi));
    for (int c = 0; c < 3; ++c) v[c] = colour ? static_cast<float>(rng.uniform(lo, hi)) : g;
  }
  return out;
}

std::vector<std::array<float, 3>> logUniformIntensities(size_t count, double ratio, bool colour, Rng& rng) {
  const double lo = 1 / std::sqrt(ratio), hi = std::sqrt(ratio);
  std::vector<std::array<float, 3>> out(count);
  for (auto& v : out) {
    const float g = static_cast<float>(rng.logUniform(lo, hi));
    for (int c = 0; c < 3; ++c) v[c] = colour ? static_cast<float>(rng.logUniform(lo, hi)) : g;
  }
  return out;
}

double angleToViewAxisDegrees(const Vec3& d) {
  return std::acos(std::clamp(static_cast<double>(d.z) / std::max(1e-12, static_cast<double>(d.norm())), -1.0, 1.0)) *
         180 / M_PI;
}

}  // namespace clps::render
