#include "support/files.hpp"

#include <cstring>

#include "support/run_tool.hpp"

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

void writeNpyF32(const fs::path& p, const std::vector<size_t>& shape, const std::vector<float>& v) {
  std::string dims;
  for (size_t d : shape) dims += std::to_string(d) + ", ";
  std::string header = "{'descr': '<f4', 'fortran_order': False, 'shape': (" + dims + "), }";
  header.append(63 - (10 + header.size()) % 64, ' ');
  header += "\n";
  std::ofstream out(p, std::ios::binary);
  out.write("\x93NUMPY\x01\x00", 8);
  const char len[2] = {static_cast<char>(header.size() & 0xff), static_cast<char>(header.size() >> 8)};
  out.write(len, 2);
  out << header;
  out.write(reinterpret_cast<const char*>(v.data()), static_cast<std::streamsize>(v.size() * sizeof(float)));
}

std::vector<float> readNpyF32(const fs::path& p, std::vector<size_t>& shape) {
  const std::string b = readFile(p);
  if (b.size() < 10 || b.compare(0, 6, "\x93NUMPY") != 0) return {};
  const size_t len = static_cast<uint8_t>(b[8]) | (static_cast<size_t>(static_cast<uint8_t>(b[9])) << 8);
  const std::string header = b.substr(10, len);
  const size_t open = header.find("'shape': (") + 10, close = header.find(')', open);
  std::string dims = header.substr(open, close - open);
  std::replace(dims.begin(), dims.end(), ',', ' ');
  std::istringstream in(dims);
  shape.clear();
  for (size_t d; in >> d;) shape.push_back(d);
  std::vector<float> v((b.size() - 10 - len) / 4);
  std::memcpy(v.data(), b.data() + 10 + len, v.size() * 4);
  return v;
}

LightsFile readLightsFile(const fs::path& p) {
  LightsFile f;
  std::istringstream in(readFile(p));
  for (std::string line; std::getline(in, line);) {
    if (line.empty() || line[0] == '#') continue;
    std::istringstream ls(line);
    std::string name;
    ls >> name;
    f.names.push_back(name);
    f.values.emplace_back();
    for (double v; ls >> v;) f.values.back().push_back(v);
  }
  return f;
}

std::string readPlyWithPython(const fs::path& p) {
  const auto r = runCommand("python3 '" CLPS_SOURCE_DIR "/tests/support/read_ply.py' '" + p.string() + "'");
  return r.exitCode == 0 ? r.out : std::string();
}

}  // namespace clps::testing
