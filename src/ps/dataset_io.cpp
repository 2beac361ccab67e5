#include "clps/ps/dataset_io.hpp"

#include <matio.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <mutex>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <random>
#include <sstream>
#include <thread>

#include "clps/util/atomic_file.hpp"
#include "clps/util/paths.hpp"
#include "clps/util/progress.hpp"

namespace clps::ps {
namespace fs = std::filesystem;

namespace {

std::string at(const std::string& file, int line) { return file + ":" + std::to_string(line) + ": "; }

// Splits into lines, keeping 1-based line numbers; strips '\r' and trailing white space.
std::vector<std::pair<int, std::string>> contentLines(const std::string& text) {
  std::vector<std::pair<int, std::string>> out;
  size_t start = 0;
  int line = 1;
  while (start <= text.size()) {
    size_t end = text.find('\n', start);
    if (end == std::string::npos) end = text.size();
    std::string s = text.substr(start, end - start);
    while (!s.empty() && std::isspace(static_cast<unsigned char>(s.back()))) s.pop_back();
    size_t first = 0;
    while (first < s.size() && std::isspace(static_cast<unsigned char>(s[first]))) ++first;
    s = s.substr(first);
    if (!s.empty() && s[0] != '#') out.emplace_back(line, s);
    if (end == text.size()) break;
    start = end + 1;
    ++line;
  }
  return out;
}

std::vector<std::string> fields(const std::string& s) {
  std::istringstream in(s);
  std::vector<std::string> out;
  std::string f;
  while (in >> f) out.push_back(f);
  return out;
}

float parseNumber(const std::string& token, const std::string& file, int line) {
  if (token.find('\0') != std::string::npos) throw InputError(at(file, line) + "not a number");
  errno = 0;
  char* end = nullptr;
  const double v = std::strtod(token.c_str(), &end);
  if (end == token.c_str() || *end != '\0') throw InputError(at(file, line) + "'" + token + "' is not a number");
  if (!std::isfinite(v) || std::fabs(v) > 3.0e38) throw InputError(at(file, line) + "'" + token + "' is not a finite number");
  return static_cast<float>(v);
}

// The largest DiLiGenT list is a few kB; a text input of more is not one (readTextFile).
constexpr size_t kMaxTextBytes = size_t{64} << 20;

// Throws InputError "<path>: cannot read (<why>)" unless `path` is a regular file.
void requireRegularFile(const fs::path& path) {
  if (const std::string why = paths::readProblem(path); !why.empty())
    throw InputError(path.string() + ": cannot read (" + why + ")");
}

void ensureOpenExrEnabled() {
  // OpenCV 4.x refuses EXR unless this is set before its first EXR decode; never override a user's choice.
  static const bool done = [] {
    setenv("OPENCV_IO_ENABLE_OPENEXR", "1", 0);
    return true;
  }();
  (void)done;
}

}  // namespace

std::string readTextFile(const fs::path& path) {
  try {
    return paths::readRegularFile(path, kMaxTextBytes);
  } catch (const clps::Error& e) {
    throw InputError(e.what());
  }
}

std::vector<float> parseNumberRows(const std::string& text, const std::string& fileName, int columns,
                                   std::vector<int>* lines) {
  std::vector<float> out;
  if (lines) lines->clear();
  for (const auto& [line, s] : contentLines(text)) {
    const auto f = fields(s);
    if (static_cast<int>(f.size()) != columns)
      throw InputError(at(fileName, line) + "expected " + std::to_string(columns) + " numbers, found " +
                       std::to_string(f.size()));
    for (const auto& token : f) out.push_back(parseNumber(token, fileName, line));
    if (lines) lines->push_back(line);
  }
  if (out.empty()) throw InputError(fileName + ": no entries");
  return out;
}

std::vector<std::string> parseFileList(const std::string& text, const std::string& fileName) {
  std::vector<std::string> out;
  for (const auto& [line, s] : contentLines(text)) {
    if (s.find('\0') != std::string::npos) throw InputError(at(fileName, line) + "file name contains a NUL byte");
    out.push_back(s);
  }
  if (out.empty()) throw InputError(fileName + ": no file names");
  return out;
}

void checkLightDirections(std::vector<float>& lights, const std::string& fileName, std::vector<std::string>& warnings,
                          const std::vector<int>& lines) {
  const size_t n = lights.size() / 3;
  for (size_t j = 0; j < n; ++j) {
    const int line = lines.empty() ? static_cast<int>(j + 1) : lines[j];
    float* d = &lights[3 * j];
    if (!std::isfinite(d[0]) || !std::isfinite(d[1]) || !std::isfinite(d[2]))
      throw InputError(at(fileName, line) + "light direction is not finite");
    const double len = std::sqrt(double(d[0]) * d[0] + double(d[1]) * d[1] + double(d[2]) * d[2]);
    if (!(len > 1e-6)) throw InputError(at(fileName, line) + "light direction is the zero vector");
    if (std::fabs(len - 1.0) > 1e-3) {
      std::ostringstream w;
      w << at(fileName, line) << "warning: light direction has length " << len << "; normalised";
      warnings.push_back(w.str());
    }
    for (int k = 0; k < 3; ++k) d[k] = static_cast<float>(d[k] / len);
    if (!(d[2] > 0)) throw InputError(at(fileName, line) + "light direction has z <= 0 (z points toward the camera)");
  }
}

void checkIntensities(const std::vector<float>& intensities, const std::string& fileName, const std::vector<int>& lines) {
  for (size_t i = 0; i < intensities.size(); ++i) {
    const int line = lines.empty() ? static_cast<int>(i / 3 + 1) : lines[i / 3];
    if (!std::isfinite(intensities[i]) || !(intensities[i] > 0))
      throw InputError(at(fileName, line) + "light intensity must be a positive number");
    // Images are divided by the intensity: below kMinIntensity a pixel value of 1 overflows float.
    if (intensities[i] < kMinIntensity) {
      char why[96];
      std::snprintf(why, sizeof why, "light intensity %g is below %g (too small to divide by)", intensities[i], kMinIntensity);
      throw InputError(at(fileName, line) + why);
    }
  }
}

GenericLights parseGenericLights(const std::string& text, const std::string& fileName) {
  GenericLights g;
  for (const auto& [line, s] : contentLines(text)) {
    const auto f = fields(s);
    if (f.size() != 4 && f.size() != 5 && f.size() != 7)
      throw InputError(at(fileName, line) + "expected '<image> <lx> <ly> <lz> [<intensity> | <r> <g> <b>]', found " +
                       std::to_string(f.size()) + " fields");
    if (f[0].find('\0') != std::string::npos) throw InputError(at(fileName, line) + "file name contains a NUL byte");
    g.files.push_back(f[0]);
    for (int k = 1; k <= 3; ++k) g.directions.push_back(parseNumber(f[k], fileName, line));
    if (f.size() == 4) {
      g.intensities.insert(g.intensities.end(), {1.f, 1.f, 1.f});
    } else if (f.size() == 5) {
      const float v = parseNumber(f[4], fileName, line);
      g.intensities.insert(g.intensities.end(), {v, v, v});
    } else {
      for (int k = 4; k <= 6; ++k) g.intensities.push_back(parseNumber(f[k], fileName, line));
    }
    g.lines.push_back(line);
  }
  if (g.files.empty()) throw InputError(fileName + ": no entries");
  checkLightDirections(g.directions, fileName, g.warnings, g.lines);
  checkIntensities(g.intensities, fileName, g.lines);
  return g;
}

DiligentLights parseDiligentLights(const std::string& filenamesText, const std::string& directionsText,
                                   const std::string& intensitiesText, const std::string& folder) {
  const std::string prefix = folder.empty() ? std::string() : folder + "/";
  const std::string fnFile = prefix + "filenames.txt", dirFile = prefix + "light_directions.txt",
                    intFile = prefix + "light_intensities.txt";
  DiligentLights d;
  d.files = parseFileList(filenamesText, fnFile);
  std::vector<int> dirLines, intLines;
  d.directions = parseNumberRows(directionsText, dirFile, 3, &dirLines);
  d.intensities = parseNumberRows(intensitiesText, intFile, 3, &intLines);
  const size_t n = d.files.size();
  if (d.directions.size() / 3 != n)
    throw InputError(dirFile + ":" + std::to_string(dirLines.back()) + ": " + std::to_string(d.directions.size() / 3) +
                     " light directions for " + std::to_string(n) + " images in " + fnFile);
  if (d.intensities.size() / 3 != n)
    throw InputError(intFile + ":" + std::to_string(intLines.back()) + ": " + std::to_string(d.intensities.size() / 3) +
                     " light intensities for " + std::to_string(n) + " images in " + fnFile);
  checkLightDirections(d.directions, dirFile, d.warnings, dirLines);
  checkIntensities(d.intensities, intFile, intLines);
  return d;
}

// ---- images -------------------------------------------------------------------------------

namespace {

// The float channels of a decoded image or a caller's array (8-bit / 255, 16-bit / 65535, float
// as stored; through OpenCV's convertTo in both cases, so an array and the file holding the same
// pixels give the same floats). `bgr`: the channels are in OpenCV's B, G, R(, A) order (files).
FloatImage toFloatImage(const cv::Mat& m, bool bgr, const std::string& what) {
  double scale;
  int bitDepth;
  switch (m.depth()) {
    case CV_8U: scale = 1.0 / 255, bitDepth = 8; break;
    case CV_16U: scale = 1.0 / 65535, bitDepth = 16; break;
    case CV_32F: scale = 1.0, bitDepth = 32; break;
    case CV_64F: scale = 1.0, bitDepth = 64; break;
    default: throw InputError(what + ": unsupported pixel type (need 8/16-bit integer or float)");
  }
  const int ch = m.channels();
  if (ch != 1 && ch != 3 && ch != 4) throw InputError(what + ": unsupported channel count " + std::to_string(ch));
  cv::Mat f;
  m.convertTo(f, CV_MAKETYPE(CV_32F, ch), scale);
  FloatImage out;
  out.width = f.cols;
  out.height = f.rows;
  out.channels = ch == 1 ? 1 : 3;
  out.bitDepth = bitDepth;
  out.data.resize(static_cast<size_t>(out.width) * out.height * out.channels);
  for (int r = 0; r < f.rows; ++r) {
    const float* src = f.ptr<float>(r);
    float* dst = out.data.data() + static_cast<size_t>(r) * out.width * out.channels;
    for (int c = 0; c < f.cols; ++c) {
      if (ch == 1) {
        dst[c] = src[c];
      } else {  // to R, G, B (alpha dropped)
        dst[3 * c] = src[ch * c + (bgr ? 2 : 0)];
        dst[3 * c + 1] = src[ch * c + 1];
        dst[3 * c + 2] = src[ch * c + (bgr ? 0 : 2)];
      }
    }
  }
  for (size_t i = 0; i < out.data.size(); ++i)
    if (!std::isfinite(out.data[i])) {
      const size_t px = i / out.channels;
      throw InputError(what + ": non-finite value (NaN or infinity) at row " + std::to_string(px / out.width) +
                       ", column " + std::to_string(px % out.width));
    }
  return out;
}

}  // namespace

FloatImage readImage(const fs::path& path) {
  ensureOpenExrEnabled();
  requireRegularFile(path);  // a name from a file list may also be too long or otherwise invalid for the OS
  cv::Mat m;
  try {
    m = cv::imread(path.string(), cv::IMREAD_UNCHANGED);
  } catch (const cv::Exception& e) {
    throw InputError(path.string() + ": cannot decode image: " + e.what());
  }
  if (m.empty()) throw InputError(path.string() + ": cannot decode image (unreadable or not PNG/TIFF/EXR)");
  return toFloatImage(m, true, path.string());
}

std::vector<uint8_t> readMask(const fs::path& path, int expectWidth, int expectHeight) {
  const FloatImage img = readImage(path);
  if (img.width != expectWidth || img.height != expectHeight)
    throw InputError(path.string() + ": mask is " + std::to_string(img.width) + " x " + std::to_string(img.height) +
                     ", the images are " + std::to_string(expectWidth) + " x " + std::to_string(expectHeight));
  std::vector<uint8_t> mask(static_cast<size_t>(img.width) * img.height, 0);
  for (size_t p = 0; p < mask.size(); ++p)
    for (int c = 0; c < img.channels; ++c)
      if (img.data[p * img.channels + c] != 0) mask[p] = 1;
  return mask;
}

namespace {

// matio reads a truncated MAT file's variable partly (the rest of its buffer uninitialised or zero)
// and reports success, so a level-5 file's top-level data elements are walked first: each tag's
// byte count must fit in the file. (Version 7.3 files are HDF5, checked by the HDF5 library.)
void checkMatNotTruncated(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::error_code ec;
  const uintmax_t size = fs::file_size(path, ec);
  if (!in || ec) throw InputError(path.string() + ": cannot read (unreadable)");
  if (size < 128) throw InputError(path.string() + ": not a MAT file (" + std::to_string(size) + " bytes, shorter than its header)");
  char header[128];
  in.read(header, 128);
  const bool little = header[126] == 'I' && header[127] == 'M', big = header[126] == 'M' && header[127] == 'I';
  if (!little && !big) return;  // not level 5: matio decides
  auto u32 = [&](const unsigned char* b) {
    return little ? uint32_t(b[0]) | uint32_t(b[1]) << 8 | uint32_t(b[2]) << 16 | uint32_t(b[3]) << 24
                  : uint32_t(b[3]) | uint32_t(b[2]) << 8 | uint32_t(b[1]) << 16 | uint32_t(b[0]) << 24;
  };
  const uint32_t version = little ? uint8_t(header[124]) | uint8_t(header[125]) << 8 : uint8_t(header[125]) | uint8_t(header[124]) << 8;
  if (version != 0x0100) return;  // 7.3 (HDF5)
  uintmax_t at = 128;
  while (at < size) {
    unsigned char tag[8];
    if (size - at < 8 || !in.seekg(static_cast<std::streamoff>(at)).read(reinterpret_cast<char*>(tag), 8))
      throw InputError(path.string() + ": truncated MAT file (a data element's tag is cut off at byte " + std::to_string(at) + ")");
    const uint32_t type = u32(tag), bytes = u32(tag + 4);
    if (type >> 16) {  // small data element: the data is inside the 8-byte tag
      at += 8;
      continue;
    }
    const uintmax_t padded = type == 15 ? bytes : (uintmax_t{bytes} + 7) / 8 * 8;  // miCOMPRESSED is not padded
    if (bytes > size - at - 8)
      throw InputError(path.string() + ": truncated MAT file (" + std::to_string(size) + " bytes; a data element at byte " +
                       std::to_string(at) + " needs " + std::to_string(uintmax_t{bytes} + 8) + ")");
    at += 8 + std::min(padded, size - at - 8);
  }
}

}  // namespace

std::vector<float> readNormalsMat(const fs::path& path, int expectWidth, int expectHeight) {
  requireRegularFile(path);  // a FIFO would block matio; a folder is not "no variable Normal_gt"
  checkMatNotTruncated(path);
  mat_t* mat = Mat_Open(path.c_str(), MAT_ACC_RDONLY);
  if (!mat) throw InputError(path.string() + ": not a readable MAT file");
  matvar_t* var = Mat_VarRead(mat, "Normal_gt");
  Mat_Close(mat);
  if (!var) throw InputError(path.string() + ": no variable Normal_gt");
  struct Free {
    matvar_t* v;
    ~Free() { Mat_VarFree(v); }
  } guard{var};
  if (var->rank != 3 || var->dims[2] != 3 || var->isComplex)
    throw InputError(path.string() + ": Normal_gt must be a real H x W x 3 array");
  const size_t H = var->dims[0], W = var->dims[1];
  if (static_cast<int>(W) != expectWidth || static_cast<int>(H) != expectHeight)
    throw InputError(path.string() + ": Normal_gt is " + std::to_string(W) + " x " + std::to_string(H) +
                     ", the images are " + std::to_string(expectWidth) + " x " + std::to_string(expectHeight));
  if (var->class_type != MAT_C_DOUBLE && var->class_type != MAT_C_SINGLE)
    throw InputError(path.string() + ": Normal_gt must be double or single");
  std::vector<float> out(H * W * 3);
  for (size_t k = 0; k < 3; ++k)
    for (size_t c = 0; c < W; ++c)
      for (size_t r = 0; r < H; ++r) {
        const size_t src = r + H * (c + W * k);  // MATLAB: column-major
        const double v = var->class_type == MAT_C_DOUBLE ? static_cast<const double*>(var->data)[src]
                                                         : static_cast<const float*>(var->data)[src];
        if (!std::isfinite(v))
          throw InputError(path.string() + ": non-finite normal at row " + std::to_string(r) + ", column " + std::to_string(c));
        out[(r * W + c) * 3 + k] = static_cast<float>(v);
      }
  return out;
}

// ---- folders ------------------------------------------------------------------------------

namespace {
// The files that mark each layout (docs/inputs.md).
bool hasDiligentLists(const fs::path& folder) {
  return paths::exists(folder / "filenames.txt") || paths::exists(folder / "light_directions.txt");
}
bool hasGenericList(const fs::path& folder) { return paths::exists(folder / "lights.txt"); }
}  // namespace

bool isObjectFolder(const fs::path& folder) { return hasDiligentLists(folder) || hasGenericList(folder); }

Layout detectLayout(const fs::path& folder) {
  if (!paths::isFolder(folder)) throw InputError(folder.string() + ": not a folder");
  const bool generic = hasGenericList(folder);
  if (generic && paths::exists(folder / "light_directions.txt"))
    throw InputError(folder.string() + ": holds both lights.txt (the generic layout) and light_directions.txt (DiLiGenT's), "
                     "so which lights belong to the images is unclear; remove one of them");
  // A filenames.txt beside lights.txt only gives clps-calibrate the images' order.
  if (generic) return Layout::Generic;
  if (hasDiligentLists(folder)) return Layout::Diligent;
  throw InputError(folder.string() +
                   ": neither a DiLiGenT folder (filenames.txt, light_directions.txt, light_intensities.txt) nor the "
                   "generic layout (lights.txt); see docs/inputs.md");
}

namespace {

// One image's grey values divided by its light's intensity `L` (RGB) into dst ([H][W]), and the
// grey values before the division into `raw` when given (method.md; grey = mean of R, G, B).
void divideByIntensity(const FloatImage& img, const float* L, float* dst, float* raw, const std::string& what) {
  const double inv[3] = {1.0 / L[0], 1.0 / L[1], 1.0 / L[2]};
  const double invMean = 3.0 / (L[0] + L[1] + L[2]);
  const size_t pixels = static_cast<size_t>(img.width) * img.height;
  for (size_t p = 0; p < pixels; ++p) {
    if (img.channels == 1) {
      dst[p] = static_cast<float>(img.data[p] * invMean);
      if (raw) raw[p] = img.data[p];
    } else {
      const float* s = &img.data[3 * p];
      dst[p] = static_cast<float>((s[0] * inv[0] + s[1] * inv[1] + s[2] * inv[2]) / 3.0);
      if (raw) raw[p] = static_cast<float>((double(s[0]) + s[1] + s[2]) / 3.0);
    }
    if (!std::isfinite(dst[p]))  // a float image's large value over a small intensity
      throw InputError(what + ": pixel " + std::to_string(p) + " divided by its light's intensity is not a finite float");
  }
}

// Decodes the images into data.images ([n][H][W], grey / intensity) on several threads, and
// data.rawImages (grey before the division) when asked. The first image fixes the size and the
// bit depth; every other must match the size (and the mask, checked by the caller).
void decodeImages(PhotometricData& data, const fs::path& folder, const std::vector<std::string>& files,
                  const std::vector<float>& intensities, const LoadOptions& options) {
  const size_t n = files.size();
  FloatImage first = readImage(folder / files[0]);  // moved into its conversion below
  data.width = first.width;
  data.height = first.height;
  const int firstDepth = first.bitDepth;
  data.images.assign(n * data.pixels(), 0.0f);
  if (options.keepRawImages) data.rawImages.assign(n * data.pixels(), 0.0f);
  std::atomic<bool> mixedDepths{false};
  std::vector<std::string> errors(n);
  std::atomic<size_t> next{0}, done{0};
  std::mutex progressMutex;
  std::unique_ptr<Progress> progress;
  if (options.progress) progress = std::make_unique<Progress>("loading " + folder.filename().string(), n);
  auto convert = [&](size_t j, FloatImage img) {  // by value: the decoded image, re-quantised in place
    const fs::path path = folder / files[j];
    if (img.width != data.width || img.height != data.height)
      throw InputError(path.string() + ": image is " + std::to_string(img.width) + " x " + std::to_string(img.height) +
                       ", " + files[0] + " is " + std::to_string(data.width) + " x " + std::to_string(data.height));
    if (img.bitDepth != firstDepth) mixedDepths = true;
    if (options.requantisation.active())  // per channel, before the grey mean, as a camera would
      for (float& v : img.data) v = options.requantisation.apply(v);
    divideByIntensity(img, &intensities[3 * j], data.images.data() + j * data.pixels(),
                      data.rawImages.empty() ? nullptr : data.rawImages.data() + j * data.pixels(), path.string());
  };
  auto worker = [&] {
    for (size_t j; (j = next++) < n;) {
      try {
        if (j == 0) convert(0, std::move(first));
        else convert(j, readImage(folder / files[j]));
      } catch (const std::exception& e) {
        errors[j] = e.what();
      }
      const size_t d = ++done;
      if (progress) {
        std::lock_guard<std::mutex> lock(progressMutex);
        progress->set(d);
      }
    }
  };
  int threads = options.threads > 0 ? options.threads : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  threads = static_cast<int>(std::min<size_t>(threads, n));
  std::vector<std::thread> pool;
  for (int t = 1; t < threads; ++t) pool.emplace_back(worker);
  worker();
  for (auto& t : pool) t.join();
  if (progress) progress->finish();
  for (const auto& e : errors)
    if (!e.empty()) throw InputError(e);
  data.bitDepth = options.requantisation.active() ? options.requantisation.bits : mixedDepths ? 0 : firstDepth;
}

std::vector<bool> keptImages(size_t n, const LoadOptions& options, const std::string& where) {
  std::vector<bool> keep(n, true);
  if (options.dropFirst < 0) throw InputError("--drop-first must be >= 0");
  for (size_t j = 0; j < std::min<size_t>(n, static_cast<size_t>(options.dropFirst)); ++j) keep[j] = false;
  for (int k : options.dropImages) {
    if (k < 1 || static_cast<size_t>(k) > n)
      throw InputError(where + ": cannot drop image " + std::to_string(k) + ": the folder has " + std::to_string(n) +
                       " images (positions are 1-based)");
    keep[k - 1] = false;
  }
  if (std::none_of(keep.begin(), keep.end(), [](bool b) { return b; }))
    throw InputError(where + ": every image was dropped");
  return keep;
}

}  // namespace

namespace {
// All zero inside the mask: nothing to score against (and a score of "0 pixels" would read as a
// result). Zero normals at some mask pixels stay allowed: they are not evaluated.
void requireTruthInMask(const PhotometricData& data, const std::string& what) {
  bool any = false;
  for (size_t p = 0; p < data.pixels() && !any; ++p)
    any = data.mask[p] && (data.normals[3 * p] != 0 || data.normals[3 * p + 1] != 0 || data.normals[3 * p + 2] != 0);
  if (!any) throw InputError(what + " is zero at every pixel of the mask (no ground truth)");
}

// A simulated export so dark that it rounds every observation inside the mask to zero leaves
// nothing to estimate from: said here, not as a method's degenerate result.
void requireSignalInMask(const PhotometricData& data, const std::string& what) {
  const size_t px = data.pixels();
  for (size_t i = 0; i < data.images.size(); ++i)
    if (data.mask[i % px] && data.images[i] != 0) return;
  throw InputError(what + " rounds every image to black inside the mask (raise the exposure)");
}
}  // namespace

PhotometricData loadFolder(const fs::path& folder, const LoadOptions& options) {
  const Layout layout = detectLayout(folder);
  PhotometricData data;
  data.name = folder.filename().empty() ? folder.parent_path().filename().string() : folder.filename().string();
  std::vector<std::string> files;
  std::vector<float> directions, intensities;
  std::string lightsFile;
  if (layout == Layout::Diligent) {
    const std::string f = folder.string();
    auto d = parseDiligentLights(readTextFile(folder / "filenames.txt"), readTextFile(folder / "light_directions.txt"),
                                 readTextFile(folder / "light_intensities.txt"), f);
    files = std::move(d.files);
    directions = std::move(d.directions);
    intensities = std::move(d.intensities);
    data.warnings = std::move(d.warnings);
    lightsFile = (folder / "light_directions.txt").string();
  } else {
    auto g = parseGenericLights(readTextFile(folder / "lights.txt"), (folder / "lights.txt").string());
    files = std::move(g.files);
    directions = std::move(g.directions);
    intensities = std::move(g.intensities);
    data.warnings = std::move(g.warnings);
    lightsFile = (folder / "lights.txt").string();
  }
  const auto keep = keptImages(files.size(), options, lightsFile);
  std::vector<std::string> keptFiles;
  std::vector<float> keptDirections, keptIntensities;
  for (size_t j = 0; j < files.size(); ++j) {
    if (!keep[j]) continue;
    keptFiles.push_back(files[j]);
    data.imageNumbers.push_back(static_cast<int>(j) + 1);
    keptDirections.insert(keptDirections.end(), &directions[3 * j], &directions[3 * j] + 3);
    keptIntensities.insert(keptIntensities.end(), &intensities[3 * j], &intensities[3 * j] + 3);
  }
  decodeImages(data, folder, keptFiles, keptIntensities, options);
  data.lights = std::move(keptDirections);
  data.imageFiles = std::move(keptFiles);

  const fs::path maskPath = folder / "mask.png";
  if (paths::exists(maskPath)) {
    data.mask = readMask(maskPath, data.width, data.height);
  } else if (layout == Layout::Diligent) {
    throw InputError(maskPath.string() + ": cannot read (missing)");
  } else {
    data.mask.assign(data.pixels(), 1);
  }
  if (data.maskedPixels() == 0) throw InputError(maskPath.string() + ": the mask is empty (no pixel inside)");
  if (options.requantisation.active()) requireSignalInMask(data, folder.string() + ": --requantise " + options.requantisation.spec);

  const fs::path normalsPath = folder / "Normal_gt.mat";
  if (options.loadNormals && paths::exists(normalsPath)) {
    data.normals = readNormalsMat(normalsPath, data.width, data.height);
    requireTruthInMask(data, normalsPath.string() + ": Normal_gt");
    if (options.flipNormalsY)
      for (size_t p = 0; p < data.pixels(); ++p) data.normals[3 * p + 1] = -data.normals[3 * p + 1];
  }
  data.checkConsistent();
  return data;
}

namespace {
std::string shapeText(const std::vector<size_t>& shape) {
  std::string s = "(";
  for (size_t i = 0; i < shape.size(); ++i) s += (i ? ", " : "") + std::to_string(shape[i]);
  return s + (shape.size() == 1 ? ",)" : ")");
}
}  // namespace

PhotometricData fromArrays(const ArrayInput& in) {
  const auto& is = in.imageShape;
  if ((is.size() != 3 && is.size() != 4) || (is.size() == 4 && is[3] != 3))
    throw InputError("images: shape " + shapeText(is) + "; expected [L, H, W] (grey) or [L, H, W, 3] (RGB)");
  if (is[0] == 0 || is[1] == 0 || is[2] == 0) throw InputError("images: shape " + shapeText(is) + " holds no pixel");
  if (is[1] > 65536 || is[2] > 65536) throw InputError("images: shape " + shapeText(is) + ": larger than 65536 pixels a side");
  const size_t n = is[0];
  const int height = static_cast<int>(is[1]), width = static_cast<int>(is[2]);
  const int channels = is.size() == 4 ? 3 : 1;
  auto expect = [](const std::string& what, const std::vector<size_t>& shape, const std::vector<size_t>& want,
                   const std::string& meaning) {
    if (shape != want) throw InputError(what + ": shape " + shapeText(shape) + "; expected " + shapeText(want) + " (" + meaning + ")");
  };

  PhotometricData data;
  data.name = in.name;
  data.width = width, data.height = height;
  expect("lights", in.lightShape, {n, 3}, "one direction per image");
  std::vector<float> directions = in.lights;
  checkLightDirections(directions, "lights", data.warnings);
  std::vector<float> intensities(3 * n, 1.0f);
  if (!in.intensityShape.empty()) {
    if (in.intensityShape.size() == 1) {
      expect("intensities", in.intensityShape, {n}, "one per image, or [L, 3] for R, G, B");
      for (size_t j = 0; j < n; ++j) intensities[3 * j] = intensities[3 * j + 1] = intensities[3 * j + 2] = in.intensities[j];
    } else {
      expect("intensities", in.intensityShape, {n, 3}, "R, G, B per image, or [L] for one per image");
      intensities = in.intensities;
    }
    checkIntensities(intensities, "intensities");
  }

  const size_t plane = data.pixels();
  data.images.assign(n * plane, 0.0f);
  int cvDepth = CV_32F;
  switch (in.imageType) {
    case PixelType::U8: cvDepth = CV_8U, data.bitDepth = 8; break;
    case PixelType::U16: cvDepth = CV_16U, data.bitDepth = 16; break;
    case PixelType::F32: cvDepth = CV_32F, data.bitDepth = 32; break;
    case PixelType::F64: cvDepth = CV_64F, data.bitDepth = 64; break;
  }
  const size_t imageBytes = plane * channels * CV_ELEM_SIZE1(cvDepth);
  for (size_t j = 0; j < n; ++j) {
    const std::string what = "images[" + std::to_string(j) + "]";
    // A header over the caller's pixels (no copy); toFloatImage converts as for a file.
    const cv::Mat m(height, width, CV_MAKETYPE(cvDepth, channels),
                    const_cast<char*>(static_cast<const char*>(in.images) + j * imageBytes));
    divideByIntensity(toFloatImage(m, false, what), &intensities[3 * j], data.images.data() + j * plane, nullptr, what);
  }
  data.lights = std::move(directions);

  if (in.maskShape.empty()) {
    data.mask.assign(plane, 1);
  } else {
    expect("mask", in.maskShape, {is[1], is[2]}, "[H, W] of the images");
    data.mask.resize(plane);
    for (size_t p = 0; p < plane; ++p) data.mask[p] = in.mask[p] != 0;
  }
  if (data.maskedPixels() == 0) throw InputError("mask: the mask is empty (no pixel inside)");
  if (!in.normalShape.empty()) {
    expect("normals", in.normalShape, {is[1], is[2], 3}, "[H, W, 3] of the images");
    for (size_t i = 0; i < in.normals.size(); ++i)
      if (!std::isfinite(in.normals[i]))
        throw InputError("normals: non-finite normal at row " + std::to_string(i / 3 / width) + ", column " +
                         std::to_string(i / 3 % width));
    data.normals = in.normals;
    requireTruthInMask(data, "normals");
  }
  data.checkConsistent();
  return data;
}

// ---- writers --------------------------------------------------------------------------------

std::string encodePng(const float* data, int width, int height, int channels, int bits) {
  if (channels != 1 && channels != 3) throw Error("encodePng: channels must be 1 or 3");
  if (bits != 8 && bits != 16) throw Error("encodePng: bits must be 8 or 16");
  const bool sixteen = bits == 16;
  const double maxv = sixteen ? 65535.0 : 255.0;
  cv::Mat m(height, width, CV_MAKETYPE(sixteen ? CV_16U : CV_8U, channels));
  for (int r = 0; r < height; ++r)
    for (int c = 0; c < width; ++c)
      for (int k = 0; k < channels; ++k) {
        const float v = data[(static_cast<size_t>(r) * width + c) * channels + k];
        const double q = std::round(std::clamp(std::isfinite(v) ? double(v) : 0.0, 0.0, 1.0) * maxv);
        const int dstK = channels == 3 ? 2 - k : k;  // RGB -> OpenCV's BGR
        if (sixteen) m.ptr<uint16_t>(r)[c * channels + dstK] = static_cast<uint16_t>(q);
        else m.ptr<uint8_t>(r)[c * channels + dstK] = static_cast<uint8_t>(q);
      }
  return encodeImage(".png", m);
}

std::string encodeImage(const std::string& extension, const cv::Mat& image) {
  std::vector<uchar> bytes;
  bool ok = false;
  try {
    ok = cv::imencode(extension, image, bytes);
  } catch (const cv::Exception& e) {
    throw Error("cannot encode a " + extension + " image: " + e.what());
  }
  if (!ok) throw Error("cannot encode a " + extension + " image");
  return std::string(bytes.begin(), bytes.end());
}

void writePng16(const fs::path& path, const float* data, int width, int height, int channels) {
  writeFileAtomically(path, encodePng(data, width, height, channels, 16));
}
void writePng8(const fs::path& path, const float* data, int width, int height, int channels) {
  writeFileAtomically(path, encodePng(data, width, height, channels, 8));
}

void writeMaskPng(const fs::path& path, const std::vector<uint8_t>& mask, int width, int height) {
  std::vector<float> v(mask.size());
  for (size_t i = 0; i < mask.size(); ++i) v[i] = mask[i] ? 1.f : 0.f;
  writePng8(path, v.data(), width, height, 1);
}

void writeNumberRows(const fs::path& path, const std::vector<float>& values, int columns) {
  std::string out;
  char buf[64];
  for (size_t i = 0; i < values.size(); ++i) {
    std::snprintf(buf, sizeof buf, "%.6f", values[i]);
    out += buf;
    out += (i + 1) % columns == 0 ? "\n" : " ";
  }
  writeFileAtomically(path, out);
}

void writeNormalsMat(const fs::path& path, const std::vector<float>& normals, int width, int height) {
  const size_t H = height, W = width;
  if (normals.size() != H * W * 3) throw Error("writeNormalsMat: normals are not " + std::to_string(W) + " x " + std::to_string(H) + " x 3");
  std::vector<double> col(H * W * 3);
  for (size_t k = 0; k < 3; ++k)
    for (size_t c = 0; c < W; ++c)
      for (size_t r = 0; r < H; ++r) col[r + H * (c + W * k)] = normals[(r * W + c) * 3 + k];
  writeFileAtomically(path, [&](const fs::path& tmp) {
    mat_t* mat = Mat_CreateVer(tmp.c_str(), nullptr, MAT_FT_MAT5);
    if (!mat) throw Error("cannot create " + path.string());
    size_t dims[3] = {H, W, 3};
    matvar_t* var = Mat_VarCreate("Normal_gt", MAT_C_DOUBLE, MAT_T_DOUBLE, 3, dims, col.data(), MAT_F_DONT_COPY_DATA);
    const int rc = var ? Mat_VarWrite(mat, var, MAT_COMPRESSION_NONE) : 1;
    if (var) Mat_VarFree(var);
    Mat_Close(mat);
    if (rc != 0) throw Error("cannot write " + path.string());
  });
}

void writeDiligentFolder(const fs::path& folder, const SceneToWrite& s) {
  const size_t px = static_cast<size_t>(s.width) * s.height;
  const size_t n = s.directions.size() / 3;
  if (n == 0 || s.images.size() != n * px * 3 || s.intensities.size() != 3 * n || s.mask.size() != px ||
      (!s.normals.empty() && s.normals.size() != 3 * px))
    throw Error("writeDiligentFolder: inconsistent scene sizes for " + folder.string());
  if (folder.empty()) throw Error("output folder: an empty path");
  writeFolderAtomically(folder, [&](const fs::path& tmp) {
    std::string names;
    char name[32];
    for (size_t j = 0; j < n; ++j) {
      std::snprintf(name, sizeof name, "%03zu.png", j + 1);
      names += std::string(name) + "\n";
      writePng16(tmp / name, &s.images[j * px * 3], s.width, s.height, 3);
    }
    writeFileAtomically(tmp / "filenames.txt", names);
    writeNumberRows(tmp / "light_directions.txt", s.directions, 3);
    writeNumberRows(tmp / "light_intensities.txt", s.intensities, 3);
    writeMaskPng(tmp / "mask.png", s.mask, s.width, s.height);
    if (!s.normals.empty()) writeNormalsMat(tmp / "Normal_gt.mat", s.normals, s.width, s.height);
  });
}

}  // namespace clps::ps
