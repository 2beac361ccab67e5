#include "clps/ps/outputs.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <fstream>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <sstream>

#include "clps/ps/dataset_io.hpp"
#include "clps/runtime/error.hpp"
#include "clps/util/atomic_file.hpp"
#include "clps/util/paths.hpp"

namespace clps::ps {
namespace fs = std::filesystem;

std::string encodeNormalPng(const std::vector<float>& normals, const std::vector<uint8_t>& mask, int width, int height,
                            int bits) {
  const size_t px = static_cast<size_t>(width) * height;
  if (normals.size() != 3 * px || mask.size() != px) throw Error("encodeNormalPng: sizes differ");
  std::vector<float> rgb(3 * px, 0.0f);
  for (size_t p = 0; p < px; ++p)
    if (mask[p])
      for (int k = 0; k < 3; ++k) rgb[3 * p + k] = 0.5f * (normals[3 * p + k] + 1.0f);
  return encodePng(rgb.data(), width, height, 3, bits);
}

void writeNormalPng(const fs::path& path, const std::vector<float>& normals, const std::vector<uint8_t>& mask, int width,
                    int height, int bits) {
  writeFileAtomically(path, encodeNormalPng(normals, mask, width, height, bits));
}

std::string encodeNpy(const std::vector<float>& data, const std::vector<size_t>& shape) {
  size_t count = 1;
  std::string dims;
  for (size_t d : shape) {
    count *= d;
    dims += std::to_string(d) + ", ";
  }
  if (count != data.size()) throw Error("encodeNpy: the shape does not match the data");
  if (shape.size() == 1) dims.pop_back();  // "(n,)"
  else if (!dims.empty()) dims.resize(dims.size() - 2);
  std::string header = "{'descr': '<f4', 'fortran_order': False, 'shape': (" + dims + "), }";
  const size_t total = 10 + header.size() + 1;
  header.append((64 - total % 64) % 64, ' ');
  header += '\n';
  std::string out = "\x93NUMPY";
  out += '\x01';
  out += '\x00';
  const uint16_t len = static_cast<uint16_t>(header.size());
  out += static_cast<char>(len & 0xff);
  out += static_cast<char>(len >> 8);
  out += header;
  out.append(reinterpret_cast<const char*>(data.data()), data.size() * sizeof(float));  // x86: little-endian
  return out;
}

void writeNpy(const fs::path& path, const std::vector<float>& data, const std::vector<size_t>& shape) {
  writeFileAtomically(path, encodeNpy(data, shape));
}

std::vector<float> parseNpy(const std::string& b, const std::string& fileName, std::vector<size_t>& shape) {
  auto bad = [&](const std::string& why) { return InputError(fileName + ": " + why); };
  if (b.size() < 10 || b.compare(0, 6, "\x93NUMPY") != 0) throw bad("not a .npy file");
  const int major = static_cast<uint8_t>(b[6]);
  if (major < 1 || major > 3) throw bad(".npy format version " + std::to_string(major) + " (1 to 3 are read)");
  // Version 1: a 2-byte header length at 8; versions 2 and 3: 4 bytes (little-endian).
  const size_t lenBytes = major == 1 ? 2 : 4, begin = 8 + lenBytes;
  if (b.size() < begin) throw bad("truncated header");
  size_t len = 0;
  for (size_t i = 0; i < lenBytes; ++i) len |= static_cast<size_t>(static_cast<uint8_t>(b[8 + i])) << (8 * i);
  if (b.size() - begin < len) throw bad("truncated header");
  const std::string header = b.substr(begin, len);
  if (header.find("'descr': '<f4'") == std::string::npos || header.find("'fortran_order': False") == std::string::npos)
    throw bad("only little-endian float32 C-order arrays are read");
  const size_t open = header.find("'shape': (");
  const size_t close = open == std::string::npos ? std::string::npos : header.find(')', open);
  if (close == std::string::npos) throw bad("no shape in the header");
  // "(H, W, 3)", "(n,)" or "()": integers separated by commas, each at most 2^31 - 1, and a size
  // (their product times 4 bytes) that does not overflow.
  shape.clear();
  size_t count = 1;
  const std::string dims = header.substr(open + 10, close - open - 10);
  std::vector<std::string> pieces(1);
  for (const char c : dims)
    if (c == ',') pieces.emplace_back();
    else if (c != ' ') pieces.back() += c;
  if (pieces.size() > 1 && pieces.back().empty()) pieces.pop_back();  // "(n,)": the trailing comma
  if (pieces.size() == 1 && pieces[0].empty()) pieces.clear();         // "()": a scalar
  for (const std::string& token : pieces) {
    if (token.empty() || token.size() > 10 || token.find_first_not_of("0123456789") != std::string::npos ||
        std::stoull(token) > 0x7fffffffULL)
      throw bad("bad dimension '" + token + "' in the shape (" + dims + "): a non-negative integer below 2^31 is needed");
    const size_t d = std::stoull(token);
    if (d != 0 && count > SIZE_MAX / sizeof(float) / d) throw bad("the shape (" + dims + ") overflows");
    count *= d, shape.push_back(d);
  }
  if (b.size() - begin - len != count * sizeof(float))
    throw bad(std::to_string(b.size() - begin - len) + " bytes of data, but the shape needs " +
              std::to_string(count * sizeof(float)));
  std::vector<float> out(count);
  if (count) std::memcpy(out.data(), b.data() + begin + len, count * sizeof(float));  // x86: little-endian
  return out;
}

std::vector<float> readNpy(const fs::path& path, std::vector<size_t>& shape) {
  // A .npy of more than 4 GiB is not a normal map of any camera.
  return parseNpy(paths::readRegularFile(path, size_t{4} << 30), path.string(), shape);
}

void errorColour(double t, float rgb[3]) {
  // A "jet"-like ramp: blue -> cyan -> green -> yellow -> red; monotone in hue, readable in print.
  t = std::clamp(t, 0.0, 1.0);
  const double r = std::clamp(1.5 - std::fabs(4 * t - 3), 0.0, 1.0);
  const double g = std::clamp(1.5 - std::fabs(4 * t - 2), 0.0, 1.0);
  const double bl = std::clamp(1.5 - std::fabs(4 * t - 1), 0.0, 1.0);
  rgb[0] = static_cast<float>(r), rgb[1] = static_cast<float>(g), rgb[2] = static_cast<float>(bl);
}

std::string encodeErrorMapPng(const std::vector<float>& errors, int width, int height, double maxDegrees) {
  if (errors.size() != static_cast<size_t>(width) * height) throw Error("encodeErrorMapPng: size mismatch");
  if (!(maxDegrees > 0) || !std::isfinite(maxDegrees)) throw Error("error map: the scale maximum must be a positive number");
  const int legendW = 90, legendH = 200;
  const int outW = width + legendW, outH = std::max(height, legendH + 20);
  cv::Mat img(outH, outW, CV_8UC3, cv::Scalar(255, 255, 255));
  auto put = [&](int r, int c, const float rgb[3]) {
    img.at<cv::Vec3b>(r, c) = cv::Vec3b(static_cast<uint8_t>(std::lround(255 * rgb[2])),
                                        static_cast<uint8_t>(std::lround(255 * rgb[1])),
                                        static_cast<uint8_t>(std::lround(255 * rgb[0])));
  };
  const float grey[3] = {0.25f, 0.25f, 0.25f};
  for (int r = 0; r < height; ++r)
    for (int c = 0; c < width; ++c) {
      const float e = errors[static_cast<size_t>(r) * width + c];
      float rgb[3];
      if (e < 0) std::copy(grey, grey + 3, rgb);
      else errorColour(e / maxDegrees, rgb);
      put(r, c, rgb);
    }
  // Legend: a vertical bar (top = maxDegrees) with three labels.
  const int x0 = width + 10, y0 = 10, barW = 18;
  for (int y = 0; y < legendH; ++y) {
    float rgb[3];
    errorColour(1.0 - static_cast<double>(y) / (legendH - 1), rgb);
    for (int x = 0; x < barW; ++x) put(y0 + y, x0 + x, rgb);
  }
  auto label = [&](const std::string& text, int y) {
    cv::putText(img, text, cv::Point(x0 + barW + 4, y), cv::FONT_HERSHEY_SIMPLEX, 0.35, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
  };
  char buf[32];
  std::snprintf(buf, sizeof buf, ">=%g deg", maxDegrees);
  label(buf, y0 + 8);
  std::snprintf(buf, sizeof buf, "%g", maxDegrees / 2);
  label(buf, y0 + legendH / 2 + 4);
  label("0 deg", y0 + legendH);
  return encodeImage(".png", img);
}

void writeErrorMapPng(const fs::path& path, const std::vector<float>& errors, int width, int height, double maxDegrees) {
  writeFileAtomically(path, encodeErrorMapPng(errors, width, height, maxDegrees));
}

}  // namespace clps::ps
