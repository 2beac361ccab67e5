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

}  // namespace clps::testing
