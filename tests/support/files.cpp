#include "support/files.hpp"

#include <unistd.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>

namespace fs = std::filesystem;

namespace clps::testing {

fs::path freshTempDir(const std::string& tag, bool create) {
  const fs::path p = fs::temp_directory_path() / ("clps-" + tag + "-" + std::to_string(getpid()));
  fs::remove_all(p);
  if (create) fs::create_directories(p);
  return p;
}

std::string readFile(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

void writePgm16(const fs::path& p, int w, int h, const std::vector<double>& v) {
  std::ofstream out(p, std::ios::binary);
  out << "P5\n" << w << " " << h << "\n65535\n";
  for (double x : v) {
    const auto q = static_cast<uint16_t>(std::lround(std::clamp(x, 0.0, 1.0) * 65535));
    out.put(static_cast<char>(q >> 8)).put(static_cast<char>(q & 0xff));
  }
}

fs::path writeLambertianSphere(const fs::path& dir) {
  constexpr int kW = kSphereW, kH = kSphereH;
  fs::create_directories(dir);
  std::string lights;
  std::vector<std::array<double, 3>> L;
  for (int j = 0; j < 12; ++j) {
    const double tilt = (15 + 20 * (j % 2)) * M_PI / 180, az = 2 * M_PI * j / 12;
    L.push_back({std::sin(tilt) * std::cos(az), std::sin(tilt) * std::sin(az), std::cos(tilt)});
    char line[128];
    std::snprintf(line, sizeof line, "img%02d.pgm %.9f %.9f %.9f\n", j, L[j][0], L[j][1], L[j][2]);
    lights += line;
  }
  std::ofstream(dir / "lights.txt") << lights;
  std::vector<double> mask(kW * kH, 0.0);
  std::vector<std::vector<double>> images(12, std::vector<double>(kW * kH, 0.0));
  for (int r = 0; r < kH; ++r)
    for (int c = 0; c < kW; ++c) {
      const double x = (c - (kW - 1) / 2.0) / kSphereRadius, y = -(r - (kH - 1) / 2.0) / kSphereRadius;
      if (x * x + y * y >= 1) continue;
      const double z = std::sqrt(1 - x * x - y * y);
      bool all = true;
      for (int j = 0; j < 12; ++j) {
        const double d = x * L[j][0] + y * L[j][1] + z * L[j][2];
        all &= d > 0;
        images[j][r * kW + c] = 0.8 * std::max(0.0, d);
      }
      mask[r * kW + c] = all ? 1.0 : 0.0;
    }
  for (int j = 0; j < 12; ++j) {
    char name[32];
    std::snprintf(name, sizeof name, "img%02d.pgm", j);
    writePgm16(dir / name, kW, kH, images[j]);
  }
  writePgm16(dir / "mask.pgm", kW, kH, mask);
  fs::rename(dir / "mask.pgm", dir / "mask.png");  // the reader goes by content, not extension
  return dir;
}

}  // namespace clps::testing
