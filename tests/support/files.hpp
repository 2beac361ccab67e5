// File helpers the tests share: fresh temporary folders, whole-file reads, 16-bit PGM images and
// a small synthetic object on disk.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

namespace clps::testing {

// <tmp>/clps-<tag>-<pid>, emptied; created unless `create` is false.
std::filesystem::path freshTempDir(const std::string& tag, bool create = true);

std::string readFile(const std::filesystem::path& p);

// Binary 16-bit PGM (big-endian samples, values in [0, 1] clamped), which OpenCV reads like PNG.
void writePgm16(const std::filesystem::path& p, int w, int h, const std::vector<double>& v);

// A Lambertian sphere (albedo 0.8, radius kSphereRadius pixels) of kSphereW x kSphereH pixels
// under 12 lights within 35 degrees of the view axis, in the generic layout (lights.txt, 16-bit
// PGM images, mask.png nonzero inside: every pixel lit by all the lights). Returns `dir`.
constexpr int kSphereW = 41, kSphereH = 37;
constexpr double kSphereRadius = 15.0;
std::filesystem::path writeLambertianSphere(const std::filesystem::path& dir);

// .npy float32 C-order arrays, read and written here independently of clps' own writer.
void writeNpyF32(const std::filesystem::path& p, const std::vector<size_t>& shape, const std::vector<float>& v);
std::vector<float> readNpyF32(const std::filesystem::path& p, std::vector<size_t>& shape);

// A generic-layout lights file: per line the image name and the numbers after it (comments skipped).
struct LightsFile {
  std::vector<std::string> names;
  std::vector<std::vector<double>> values;
};
LightsFile readLightsFile(const std::filesystem::path& p);

// tests/support/read_ply.py on a PLY file: its JSON line (empty when python3 failed).
std::string readPlyWithPython(const std::filesystem::path& p);

}  // namespace clps::testing
