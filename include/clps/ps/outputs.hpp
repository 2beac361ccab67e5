// Result files of the tools (docs/inputs.md, "Outputs"). Every file is written atomically
// (temporary name in the same folder, then rename): a failed run leaves no half-written file.
//
// Normal-map pictures: RGB = (n + 1) / 2 with n in camera coordinates (x right, y up, z toward the
// camera), each pixel at its own image position (row 0 at the top): a normal facing up (+y) is
// green-bright, facing right (+x) red-bright, facing the camera blue-bright. Outside the mask black.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

namespace clps::ps {

// The encode* forms return the file's bytes (for tools that build every output before writing any);
// the write* forms write them atomically.

// bits: 8 or 16. normals [height][width][3].
std::string encodeNormalPng(const std::vector<float>& normals, const std::vector<uint8_t>& mask, int width, int height,
                            int bits);
void writeNormalPng(const std::filesystem::path& path, const std::vector<float>& normals, const std::vector<uint8_t>& mask,
                    int width, int height, int bits);

// NumPy .npy, little-endian float32, C order, the given shape (e.g. {height, width, 3}).
std::string encodeNpy(const std::vector<float>& data, const std::vector<size_t>& shape);
void writeNpy(const std::filesystem::path& path, const std::vector<float>& data, const std::vector<size_t>& shape);
// The array of a .npy file's bytes: format version 1, 2 or 3, little-endian float32 ('<f4'), C
// order, any number of dimensions; the data must be exactly what the shape says. Anything else (a
// bad header, a shape whose size overflows, a short or long payload) throws InputError naming
// `fileName`. From memory, so that it can be fuzzed (tests/fuzz/fuzz_npy.cpp).
std::vector<float> parseNpy(const std::string& bytes, const std::string& fileName, std::vector<size_t>& shape);
// parseNpy of a regular file (a FIFO or a folder is refused before it is read, as every input).
std::vector<float> readNpy(const std::filesystem::path& path, std::vector<size_t>& shape);

// Angular-error picture: errors in degrees ([height][width], negative = not evaluated, drawn dark
// grey) on a colour scale from 0 (blue) to maxDegrees and above (red), with a legend bar to the
// right labelled in degrees. 8-bit RGB PNG, (width + legend) x max(height, legend height).
std::string encodeErrorMapPng(const std::vector<float>& errors, int width, int height, double maxDegrees = 45.0);
void writeErrorMapPng(const std::filesystem::path& path, const std::vector<float>& errors, int width, int height,
                      double maxDegrees = 45.0);

// The colour of the error scale at t in [0, 1] (RGB in [0, 1]); exposed for tests.
void errorColour(double t, float rgb[3]);

}  // namespace clps::ps
