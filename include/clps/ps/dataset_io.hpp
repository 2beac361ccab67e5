// Reading and writing photometric stereo captures (docs/inputs.md).
//
// Readers: the DiLiGenT layout (filenames.txt, the listed images, light_directions.txt,
// light_intensities.txt, mask.png, optional Normal_gt.mat) and the generic layout for users' own
// captures (lights.txt naming each image with its direction and optional intensity; mask.png and
// Normal_gt.mat optional). Images: 8/16-bit PNG, 16-bit TIFF, float EXR, grey or RGB(A).
// Every bad input throws clps::ps::InputError naming the file (and the line for text files).
//
// Text parsers work on strings (file name only for messages), so they can be fuzzed from memory
// (tests/fuzz/).
//
// Writers (used by the renderer to write scenes in the DiLiGenT layout): every file is written to
// a temporary name and renamed; writeDiligentFolder writes into a temporary sibling folder and
// renames it into place, so a failed write leaves no half-written scene.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "clps/ps/observation_map.hpp"
#include "clps/ps/requantisation.hpp"
#include "clps/runtime/error.hpp"

namespace cv {
class Mat;
}

namespace clps::ps {

// Bad input: a missing, unreadable or inconsistent file. what() names the file (and line).
class InputError : public clps::Error {
 public:
  using clps::Error::Error;
};

// ---- text files (from memory) -------------------------------------------------------------

// The whole of a text input: a regular file of at most 64 MiB (a FIFO, a device such as a link to
// /dev/zero, or a folder is refused before it is read); InputError "<file>: cannot read (<why>)".
std::string readTextFile(const std::filesystem::path& path);

// A text file of rows of `columns` numbers each (light_directions.txt: 3, light_intensities.txt:
// 3 or 1). Blank lines and lines starting with '#' are skipped. Throws InputError "<file>:<line>:
// ..." for a wrong number of fields, a non-number, a NaN or infinity. Returns [rows][columns].
// `lines`, when given, receives each row's line number in the file.
std::vector<float> parseNumberRows(const std::string& text, const std::string& fileName, int columns,
                                   std::vector<int>* lines = nullptr);

// filenames.txt: one image name per line (blank lines skipped); no name may be empty.
std::vector<std::string> parseFileList(const std::string& text, const std::string& fileName);

// Checks light directions ([n][3]) in place: a zero or non-finite vector is an error; a vector
// whose length differs from 1 by more than 1e-3 is normalised and a warning naming the file and
// line is appended; z <= 0 (a light behind the surface plane) is an error. `lines` gives each
// row's line number in the file (empty: row + 1).
void checkLightDirections(std::vector<float>& lights, const std::string& fileName, std::vector<std::string>& warnings,
                          const std::vector<int>& lines = {});

// Intensities [n][3]: every value must be finite and >= kMinIntensity (a smaller one, e.g. a
// denormal 1e-40, turns image / intensity into infinity).
constexpr float kMinIntensity = 1e-30f;
void checkIntensities(const std::vector<float>& intensities, const std::string& fileName, const std::vector<int>& lines = {});

// The generic layout's lights file: one line per image,
//   <image file> <lx> <ly> <lz> [<intensity> | <r> <g> <b>]
// ('#' comments, blank lines skipped; the file name must not contain white space). Intensities
// default to 1. Directions are checked as above.
struct GenericLights {
  std::vector<std::string> files;
  std::vector<float> directions;   // [n][3]
  std::vector<float> intensities;  // [n][3]
  std::vector<int> lines;          // line number of each entry
  std::vector<std::string> warnings;
};
GenericLights parseGenericLights(const std::string& text, const std::string& fileName);

// The DiLiGenT text files together: counts must agree (filenames vs directions vs intensities).
struct DiligentLights {
  std::vector<std::string> files;
  std::vector<float> directions;   // [n][3]
  std::vector<float> intensities;  // [n][3]
  std::vector<std::string> warnings;
};
DiligentLights parseDiligentLights(const std::string& filenamesText, const std::string& directionsText,
                                   const std::string& intensitiesText, const std::string& folder = {});

// ---- loading a folder ---------------------------------------------------------------------

struct LoadOptions {
  int dropFirst = 0;              // drop the first N images (DiLiGenT's bear: 20)
  std::vector<int> dropImages;    // drop these images (1-based positions in the folder's order)
  bool flipNormalsY = false;      // flip the ground truth's vertical axis: n_y -> -n_y
  bool loadNormals = true;        // read Normal_gt.mat when present
  bool keepRawImages = false;     // also keep PhotometricData::rawImages (the error analysis's grey levels)
  bool progress = true;           // a progress line while decoding images
  int threads = 0;                // image decoding threads; 0: hardware concurrency
  Requantisation requantisation;  // a simulated export of the images (requantisation.hpp); none by default
};

enum class Layout { Diligent, Generic };
// Generic when the folder has lights.txt (a filenames.txt beside it only orders the images for
// clps-calibrate), else Diligent when it has filenames.txt or light_directions.txt; InputError
// when it has both lights.txt and light_directions.txt, or neither layout's files.
Layout detectLayout(const std::filesystem::path& folder);
// Whether `folder` holds an object in either layout (detectLayout would succeed).
bool isObjectFolder(const std::filesystem::path& folder);
PhotometricData loadFolder(const std::filesystem::path& folder, const LoadOptions& options = {});

// An object given as arrays in memory (the Python package's clps.Input.from_arrays), checked as
// loadFolder checks files; each problem is an InputError naming the argument ("images", "lights",
// "intensities", "mask", "normals") and, for a row of lights, its 1-based row ("lights:3: ...").
//   images       C-order pixels of shape [L][H][W] (grey) or [L][H][W][3] (R, G, B), as 8- or
//                16-bit integers (fractions of full scale, as in files) or floats (as stored)
//   lights       [L][3] directions (normalised with a warning when not unit, as files are)
//   intensities  [L] (one per light), [L][3] (R, G, B) or empty (all 1)
//   mask         [H][W], non-zero = inside, or empty (every pixel inside)
//   normals      [H][W][3] ground truth or empty
enum class PixelType { U8, U16, F32, F64 };
struct ArrayInput {
  PixelType imageType = PixelType::F32;
  const void* images = nullptr;
  std::vector<size_t> imageShape;
  std::vector<float> lights, intensities, normals;
  std::vector<size_t> lightShape, intensityShape, normalShape;
  std::vector<uint8_t> mask;
  std::vector<size_t> maskShape;
  std::string name = "arrays";
};
PhotometricData fromArrays(const ArrayInput& input);

// Reads one image as float channels in [0, 1] (8-bit / 255, 16-bit / 65535, float as stored),
// in R, G, B order (alpha dropped); channels() is 1 or 3. Throws InputError naming the file.
struct FloatImage {
  int width = 0, height = 0, channels = 0;
  int bitDepth = 0;  // bits per channel in the file: 8, 16, 32 (float) or 64 (double)
  std::vector<float> data;  // [height][width][channels]
};
FloatImage readImage(const std::filesystem::path& path);

// Mask from an image: nonzero in any channel = inside.
std::vector<uint8_t> readMask(const std::filesystem::path& path, int expectWidth, int expectHeight);

// Normal_gt.mat (variable Normal_gt, H x W x 3 double or single): [H][W][3] float.
std::vector<float> readNormalsMat(const std::filesystem::path& path, int expectWidth, int expectHeight);

// ---- writing (atomic) -----------------------------------------------------------------------

// PNG bytes in memory (what writePng8/16 write), for tools that build every output before writing
// any: `bits` 8 or 16, floats in [0, 1] (clamped; value * (2^bits - 1) rounded; non-finite = 0),
// `channels` 1 or 3 given in R, G, B order, data [height][width][channels].
std::string encodePng(const float* data, int width, int height, int channels, int bits);
// An OpenCV image encoded in memory in the format of `extension` (".png", ".tif").
std::string encodeImage(const std::string& extension, const cv::Mat& image);

// 16-bit PNG from floats in [0, 1] (clamped; value * 65535 rounded), `channels` 1 or 3 given in
// R, G, B order, data [height][width][channels].
void writePng16(const std::filesystem::path& path, const float* data, int width, int height, int channels);
// 8-bit PNG likewise (value * 255 rounded).
void writePng8(const std::filesystem::path& path, const float* data, int width, int height, int channels);
// Mask as an 8-bit grey PNG, 255 inside.
void writeMaskPng(const std::filesystem::path& path, const std::vector<uint8_t>& mask, int width, int height);
// Rows of numbers, `columns` per row, "%.6f" separated by spaces.
void writeNumberRows(const std::filesystem::path& path, const std::vector<float>& values, int columns);
// Normal_gt.mat: MATLAB v5, variable Normal_gt, H x W x 3 double.
void writeNormalsMat(const std::filesystem::path& path, const std::vector<float>& normals, int width, int height);

// A scene for writeDiligentFolder.
struct SceneToWrite {
  int width = 0, height = 0;
  std::vector<float> images;       // [n][height][width][3] RGB radiance (clamped to [0, 1])
  std::vector<float> directions;   // [n][3]
  std::vector<float> intensities;  // [n][3]
  std::vector<uint8_t> mask;       // [height][width]
  std::vector<float> normals;      // [height][width][3] or empty
};
// Writes filenames.txt, 001.png.. (16-bit RGB), light_directions.txt, light_intensities.txt,
// mask.png and Normal_gt.mat (when normals are given) into `folder`, which must not exist: the
// files go to a temporary sibling folder that is renamed to `folder` at the end.
void writeDiligentFolder(const std::filesystem::path& folder, const SceneToWrite& scene);

}  // namespace clps::ps
