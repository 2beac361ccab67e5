// Reading and writing captures (include/clps/ps/dataset_io.hpp) with real files in a temporary
// folder: a Lambertian sphere computed analytically, written in the DiLiGenT layout and recovered
// by least squares; the formats (8/16-bit PNG, 16-bit TIFF, float EXR, grey); the generic layout;
// and every bad input a reader refuses (missing, truncated, malformed, inconsistent), each naming
// the file and, for text files, the line.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include "clps/ps/classical.hpp"
#include "clps/ps/dataset_io.hpp"
#include "clps/ps/evaluation.hpp"
#include "clps/ps/outputs.hpp"
#include "support/harness.hpp"

using namespace clps::ps;
namespace fs = std::filesystem;

namespace {

class TempDir {
 public:
  TempDir() {
    static int counter = 0;
    path_ = fs::temp_directory_path() / ("clps-ps-io-" + std::to_string(getpid()) + "-" + std::to_string(counter++));
    fs::remove_all(path_);
    fs::create_directories(path_);
  }
  ~TempDir() { fs::remove_all(path_); }
  const fs::path& path() const { return path_; }

 private:
  fs::path path_;
};

void writeText(const fs::path& p, const std::string& s) { std::ofstream(p, std::ios::binary) << s; }

// A Lambertian sphere of radius r (pixels) centred in a w x h image, lit by `lights`, albedo 0.7,
// intensities (1.2, 1.0, 0.8): every channel = albedo * L_c * max(0, n.l). The mask holds the
// pixels lit by every light (no attached shadow: least squares is then exact up to quantisation).
SceneToWrite lambertianSphere(int w, int h, double r, const std::vector<float>& lights) {
  SceneToWrite s;
  s.width = w;
  s.height = h;
  s.directions = lights;
  const size_t n = lights.size() / 3, px = static_cast<size_t>(w) * h;
  const float L[3] = {1.2f, 1.0f, 0.8f};
  for (size_t j = 0; j < n; ++j) s.intensities.insert(s.intensities.end(), L, L + 3);
  s.images.assign(n * px * 3, 0.f);
  s.mask.assign(px, 0);
  s.normals.assign(3 * px, 0.f);
  for (int row = 0; row < h; ++row)
    for (int col = 0; col < w; ++col) {
      const double x = (col - (w - 1) / 2.0) / r, y = -(row - (h - 1) / 2.0) / r;  // y up
      if (x * x + y * y >= 1) continue;
      const double nv[3] = {x, y, std::sqrt(1 - x * x - y * y)};
      const size_t p = static_cast<size_t>(row) * w + col;
      bool litByAll = true;
      for (size_t j = 0; j < n; ++j) {
        const double d = nv[0] * lights[3 * j] + nv[1] * lights[3 * j + 1] + nv[2] * lights[3 * j + 2];
        litByAll &= d > 0;
        for (int c = 0; c < 3; ++c) s.images[(j * px + p) * 3 + c] = static_cast<float>(0.7 * L[c] * std::max(0.0, d) / 1.5);
      }
      s.mask[p] = litByAll;
      for (int k = 0; k < 3; ++k) s.normals[3 * p + k] = static_cast<float>(nv[k]);
    }
  return s;
}

std::vector<float> ringOfLights(int n, double tiltDeg) {
  std::vector<float> l;
  for (int j = 0; j < n; ++j) {
    const double tilt = (j % 3 + 1) * tiltDeg / 3 * M_PI / 180, az = 2 * M_PI * j / n;
    l.insert(l.end(), {static_cast<float>(std::sin(tilt) * std::cos(az)), static_cast<float>(std::sin(tilt) * std::sin(az)),
                       static_cast<float>(std::cos(tilt))});
  }
  return l;
}

// Expects f() to throw InputError whose message contains every fragment.
template <typename F>
void expectInputError(F f, const std::vector<std::string>& fragments) {
  try {
    f();
    ADD_FAILURE() << "no error; expected one mentioning " << fragments.front();
  } catch (const InputError& e) {
    for (const auto& frag : fragments) EXPECT_NE(std::string(e.what()).find(frag), std::string::npos) << e.what() << "\nmissing: " << frag;
  }
}

LoadOptions quiet() {
  LoadOptions o;
  o.progress = false;
  return o;
}

}  // namespace

TEST(DatasetIo, AnalyticLambertianSphereIsRecoveredByLeastSquaresUnderATenthOfADegree) {
  TempDir tmp;
  const auto scene = lambertianSphere(71, 63, 28.5, ringOfLights(24, 40));
  const fs::path dir = tmp.path() / "sphere";
  writeDiligentFolder(dir, scene);
  const auto data = loadFolder(dir, quiet());
  ASSERT_EQ(data.numLights(), 24);
  ASSERT_TRUE(data.hasNormals());
  ASSERT_GT(data.maskedPixels(), 1000u);
  const auto stats = errorStats(angularErrorMap(solveLeastSquares(data), data.normals, data.mask));
  std::cout << humanLine("analytic sphere lstsq", stats) << " (mean " << stats.mean << " deg)\n";
  EXPECT_LT(stats.mean, 0.1);
  EXPECT_GT(stats.under10, 0.999);
}

TEST(DatasetIo, DiligentRoundTripKeepsValuesLightsMaskAndNormals) {
  TempDir tmp;
  auto scene = lambertianSphere(17, 13, 6.0, ringOfLights(5, 30));
  scene.intensities[4] = 2.0f;  // light 1's green differs: grey must divide per channel
  const fs::path dir = tmp.path() / "obj";
  writeDiligentFolder(dir, scene);
  EXPECT_THROW(writeDiligentFolder(dir, scene), clps::Error);  // never overwrites
  for (const char* f : {"filenames.txt", "001.png", "005.png", "light_directions.txt", "light_intensities.txt", "mask.png", "Normal_gt.mat"})
    EXPECT_TRUE(fs::exists(dir / f)) << f;
  const auto d = loadFolder(dir, quiet());
  ASSERT_EQ(d.width, 17);
  ASSERT_EQ(d.height, 13);
  EXPECT_EQ(d.mask, scene.mask);
  for (size_t i = 0; i < d.normals.size(); ++i) ASSERT_EQ(d.normals[i], scene.normals[i]);
  for (size_t i = 0; i < d.lights.size(); ++i) EXPECT_NEAR(d.lights[i], scene.directions[i], 2e-6);
  const size_t px = d.pixels();
  for (int j = 0; j < 5; ++j)
    for (size_t p = 0; p < px; ++p) {
      double grey = 0;
      for (int c = 0; c < 3; ++c) {
        const double q = std::round(std::clamp(scene.images[(j * px + p) * 3 + c], 0.f, 1.f) * 65535) / 65535;
        grey += q / scene.intensities[3 * j + c] / 3;
      }
      ASSERT_NEAR(d.images[j * px + p], grey, 1e-6) << "light " << j << " pixel " << p;
    }
}

// fromArrays (the Python package's input): the pixels of a folder's 16-bit PNGs given as arrays
// give the folder's data bit for bit; wrong shapes and values name the argument.
TEST(DatasetIo, ArraysOfTheFilesPixelsGiveTheLoadedDataAndBadArraysNameTheArgument) {
  TempDir tmp;
  auto scene = lambertianSphere(9, 7, 3.0, ringOfLights(4, 30));
  scene.intensities[4] = 2.0f;
  const fs::path dir = tmp.path() / "obj";
  writeDiligentFolder(dir, scene);
  const auto d = loadFolder(dir, quiet());
  std::vector<uint16_t> pixels(scene.images.size());
  for (size_t i = 0; i < pixels.size(); ++i)
    pixels[i] = static_cast<uint16_t>(std::round(std::clamp(scene.images[i], 0.f, 1.f) * 65535));
  ArrayInput in;
  in.imageType = PixelType::U16;
  in.images = pixels.data();
  in.imageShape = {4, 7, 9, 3};
  in.lights = scene.directions;
  in.lightShape = {4, 3};
  in.intensities = scene.intensities;
  in.intensityShape = {4, 3};
  in.mask = scene.mask;
  in.maskShape = {7, 9};
  in.normals = scene.normals;
  in.normalShape = {7, 9, 3};
  const auto a = fromArrays(in);
  EXPECT_EQ(a.images, d.images);
  EXPECT_EQ(a.mask, d.mask);
  EXPECT_EQ(a.normals, d.normals);
  EXPECT_EQ(a.bitDepth, 16);

  auto bad = [&](auto change, const std::string& fragment) {
    ArrayInput b = in;
    change(b);
    expectInputError([&] { fromArrays(b); }, {fragment});
  };
  bad([](ArrayInput& b) { b.imageShape = {4, 7, 9, 4}; }, "images: shape (4, 7, 9, 4); expected [L, H, W]");
  bad([](ArrayInput& b) { b.lightShape = {3, 3}; }, "lights: shape (3, 3); expected (4, 3)");
  bad([](ArrayInput& b) { b.lights[5] = -1; }, "lights:2: light direction has z <= 0");
  bad([](ArrayInput& b) { b.intensities[0] = 0; }, "intensities:1: light intensity must be a positive number");
  bad([](ArrayInput& b) { b.intensityShape = {4, 1}; }, "intensities: shape (4, 1); expected (4, 3)");
  bad([](ArrayInput& b) { std::fill(b.mask.begin(), b.mask.end(), 0); }, "mask: the mask is empty");
  bad([](ArrayInput& b) { b.maskShape = {9, 7}; }, "mask: shape (9, 7); expected (7, 9)");
  bad([](ArrayInput& b) { std::fill(b.normals.begin(), b.normals.end(), 0.f); }, "normals is zero at every pixel of the mask");
  std::vector<float> inf(4 * 7 * 9, INFINITY);
  bad([&](ArrayInput& b) { b.imageType = PixelType::F32, b.images = inf.data(), b.imageShape = {4, 7, 9}; },
      "images[0]: non-finite value (NaN or infinity) at row 0, column 0");
}

TEST(DatasetIo, GenericLayoutReadsEveryFormatAndDefaultsIntensitiesAndMask) {
  TempDir tmp;
  const fs::path dir = tmp.path();
  const int w = 6, h = 4;
  cv::Mat png8(h, w, CV_8UC3), png16(h, w, CV_16UC1), tif16(h, w, CV_16UC3), exr(h, w, CV_32FC3);
  for (int r = 0; r < h; ++r)
    for (int c = 0; c < w; ++c) {
      png8.at<cv::Vec3b>(r, c) = cv::Vec3b(10 * c, 20 + r, 255);  // BGR
      png16.at<uint16_t>(r, c) = static_cast<uint16_t>(1000 * c + r);
      tif16.at<cv::Vec3w>(r, c) = cv::Vec3w(65535, 0, static_cast<uint16_t>(300 * r));
      exr.at<cv::Vec3f>(r, c) = cv::Vec3f(0.25f, 1.5f, 0.125f * c);
    }
  ASSERT_TRUE(cv::imwrite((dir / "a.png").string(), png8));
  ASSERT_TRUE(cv::imwrite((dir / "b.png").string(), png16));
  ASSERT_TRUE(cv::imwrite((dir / "c.tif").string(), tif16));
  const bool haveExr = [&] {
    setenv("OPENCV_IO_ENABLE_OPENEXR", "1", 0);
    try {
      return cv::imwrite((dir / "d.exr").string(), exr);
    } catch (const cv::Exception&) {
      return false;
    }
  }();
  std::string lights = "# generic layout\na.png 0 0 1\nb.png 0.1 0 0.994987 2\nc.tif 0 0.2 0.979796 1 2 4\n";
  if (haveExr) lights += "d.exr 0 0 2\n";  // not unit: normalised with a warning
  writeText(dir / "lights.txt", lights);
  EXPECT_EQ(detectLayout(dir), Layout::Generic);
  const auto d = loadFolder(dir, quiet());
  ASSERT_EQ(d.numLights(), haveExr ? 4 : 3);
  EXPECT_EQ(d.maskedPixels(), static_cast<size_t>(w * h));  // no mask.png: every pixel
  const size_t px = d.pixels();
  const int r = 2, c = 3;
  const size_t p = r * w + c;
  EXPECT_NEAR(d.images[0 * px + p], (255.0 + (20 + r) + 10.0 * c) / 255 / 3, 1e-6);   // 8-bit RGB, intensity 1
  EXPECT_NEAR(d.images[1 * px + p], (1000.0 * c + r) / 65535 / 2, 1e-6);               // 16-bit grey / 2
  EXPECT_NEAR(d.images[2 * px + p], (300.0 * r / 65535 / 1 + 0 / 2.0 + 1.0 / 4) / 3, 1e-6);  // 16-bit TIFF, R G B
  if (haveExr) {
    EXPECT_NEAR(d.images[3 * px + p], (0.125 * c + 1.5 + 0.25) / 3, 1e-6);  // EXR floats as stored
    ASSERT_EQ(d.warnings.size(), 1u);
    EXPECT_NE(d.warnings[0].find("lights.txt:5"), std::string::npos) << d.warnings[0];
    EXPECT_FLOAT_EQ(d.lights[11], 1.0f);
  } else {
    std::cout << "note: this OpenCV cannot write EXR; EXR reading untested here\n";
  }
}

TEST(DatasetIo, ParsersNameTheFileAndLine) {
  expectInputError([] { parseNumberRows("1 2 3\n\n1 2\n", "dirs.txt", 3); }, {"dirs.txt:3", "expected 3"});
  expectInputError([] { parseNumberRows("1 2 3\n1 x 3\n", "dirs.txt", 3); }, {"dirs.txt:2", "'x'"});
  expectInputError([] { parseNumberRows("1 2 3\nnan 0 1\n", "dirs.txt", 3); }, {"dirs.txt:2", "finite"});
  expectInputError([] { parseNumberRows("# only a comment\n", "dirs.txt", 3); }, {"dirs.txt", "no entries"});
  expectInputError([] { parseGenericLights("a.png 0 0 1\nb.png 0 0\n", "lights.txt"); }, {"lights.txt:2"});
  expectInputError([] { parseGenericLights("a.png 0 0 1 0\n", "lights.txt"); }, {"lights.txt:1", "positive"});
  expectInputError([] { parseGenericLights("a.png 0 0 1 -1 1 1\n", "lights.txt"); }, {"lights.txt:1", "positive"});
  expectInputError([] { parseGenericLights("a.png 0 0 0\n", "lights.txt"); }, {"lights.txt:1", "zero vector"});
  expectInputError([] { parseGenericLights("a.png 0 0 -1\n", "lights.txt"); }, {"lights.txt:1", "z <= 0"});
  expectInputError([] { parseDiligentLights("a.png\nb.png\n", "0 0 1\n0 0 1\n0 0 1\n", "1 1 1\n1 1 1\n", "obj"); },
                   {"obj/light_directions.txt:3", "3 light directions for 2 images"});
  expectInputError([] { parseDiligentLights("a.png\nb.png\n", "0 0 1\n0 0 1\n", "1 1 1\n", "obj"); },
                   {"obj/light_intensities.txt:1", "1 light intensities for 2 images"});
  expectInputError([] { parseDiligentLights("a.png\n", "0 0 1\n", "1 0 1\n", "obj"); }, {"obj/light_intensities.txt:1", "positive"});
  std::vector<std::string> warnings;
  std::vector<float> l = {0, 0, 2, 0.6f, 0, 0.8f};
  checkLightDirections(l, "dirs.txt", warnings, {4, 9});
  ASSERT_EQ(warnings.size(), 1u);
  EXPECT_NE(warnings[0].find("dirs.txt:4"), std::string::npos);
  EXPECT_FLOAT_EQ(l[2], 1.f);
}

TEST(DatasetIo, BadFoldersNameTheFile) {
  TempDir tmp;
  const auto scene = lambertianSphere(9, 8, 3.5, ringOfLights(4, 30));
  const fs::path good = tmp.path() / "good";
  writeDiligentFolder(good, scene);
  auto copy = [&](const std::string& name) {
    const fs::path p = tmp.path() / name;
    fs::copy(good, p, fs::copy_options::recursive);
    return p;
  };
  expectInputError([&] { loadFolder(tmp.path() / "none", quiet()); }, {"none", "not a folder"});
  const fs::path empty = tmp.path() / "empty";
  fs::create_directory(empty);
  expectInputError([&] { loadFolder(empty, quiet()); }, {"empty", "lights.txt"});

  fs::path p = copy("missing-image");
  fs::remove(p / "003.png");
  expectInputError([&] { loadFolder(p, quiet()); }, {"missing-image/003.png", "missing"});
  p = copy("garbage-image");
  writeText(p / "002.png", "this is not a png");
  expectInputError([&] { loadFolder(p, quiet()); }, {"garbage-image/002.png", "decode"});
  p = copy("missing-intensities");
  fs::remove(p / "light_intensities.txt");
  expectInputError([&] { loadFolder(p, quiet()); }, {"missing-intensities/light_intensities.txt", "missing"});
  p = copy("count");
  writeText(p / "light_directions.txt", "0 0 1\n0 0 1\n0 0 1\n0 0 1\n0.1 0 0.99498744\n");
  expectInputError([&] { loadFolder(p, quiet()); }, {"count/light_directions.txt:5", "5 light directions for 4 images"});
  p = copy("nan-light");
  writeText(p / "light_directions.txt", "0 0 1\n0 0 1\n0 NaN 1\n0 0 1\n");
  expectInputError([&] { loadFolder(p, quiet()); }, {"nan-light/light_directions.txt:3"});
  p = copy("zero-intensity");
  writeText(p / "light_intensities.txt", "1 1 1\n1 1 1\n1 1 1\n1 0 1\n");
  expectInputError([&] { loadFolder(p, quiet()); }, {"zero-intensity/light_intensities.txt:4", "positive"});
  p = copy("negative-intensity");
  writeText(p / "light_intensities.txt", "1 1 1\n-1 1 1\n1 1 1\n1 1 1\n");
  expectInputError([&] { loadFolder(p, quiet()); }, {"negative-intensity/light_intensities.txt:2", "positive"});
  p = copy("size");
  {
    std::vector<float> small(8 * 7 * 3, 0.5f);
    fs::remove(p / "004.png");
    writePng16(p / "004.png", small.data(), 8, 7, 3);
  }
  expectInputError([&] { loadFolder(p, quiet()); }, {"size/004.png", "8 x 7", "9 x 8"});
  p = copy("mask-size");
  {
    std::vector<uint8_t> m(10 * 8, 1);
    fs::remove(p / "mask.png");
    writeMaskPng(p / "mask.png", m, 10, 8);
  }
  expectInputError([&] { loadFolder(p, quiet()); }, {"mask-size/mask.png", "10 x 8"});
  p = copy("empty-mask");
  {
    std::vector<uint8_t> m(9 * 8, 0);
    fs::remove(p / "mask.png");
    writeMaskPng(p / "mask.png", m, 9, 8);
  }
  expectInputError([&] { loadFolder(p, quiet()); }, {"empty-mask/mask.png", "empty"});
  p = copy("no-mask");
  fs::remove(p / "mask.png");
  expectInputError([&] { loadFolder(p, quiet()); }, {"no-mask/mask.png", "missing"});
  p = copy("bad-mat");
  writeText(p / "Normal_gt.mat", "not a mat file");
  expectInputError([&] { loadFolder(p, quiet()); }, {"bad-mat/Normal_gt.mat"});
  p = copy("unit");
  writeText(p / "light_directions.txt", "0 0 1\n0 0 1\n0 0 3\n0 0 1\n");
  const auto d = loadFolder(p, quiet());
  ASSERT_EQ(d.warnings.size(), 1u);
  EXPECT_NE(d.warnings[0].find("unit/light_directions.txt:3"), std::string::npos) << d.warnings[0];
  EXPECT_EQ(d.lights[8], 1.0f);
  LoadOptions drop = quiet();
  drop.dropImages = {5};
  expectInputError([&] { loadFolder(good, drop); }, {"cannot drop image 5", "4 images"});
  drop.dropImages = {};
  drop.dropFirst = 4;
  expectInputError([&] { loadFolder(good, drop); }, {"every image was dropped"});
}

TEST(DatasetIo, NanInAFloatImageNamesTheFileAndPixel) {
  TempDir tmp;
  setenv("OPENCV_IO_ENABLE_OPENEXR", "1", 0);
  cv::Mat exr(3, 4, CV_32FC1, cv::Scalar(0.5f));
  exr.at<float>(1, 2) = std::nanf("");
  bool ok = false;
  try {
    ok = cv::imwrite((tmp.path() / "n.exr").string(), exr);
  } catch (const cv::Exception&) {
  }
  if (!ok) GTEST_SKIP() << "this OpenCV cannot write EXR";
  expectInputError([&] { readImage(tmp.path() / "n.exr"); }, {"n.exr", "row 1, column 2"});
}

TEST(DatasetIo, WritersLeaveNothingBehindOnFailure) {
  TempDir tmp;
  SceneToWrite bad;
  bad.width = 3;
  bad.height = 2;
  bad.directions = {0, 0, 1};
  EXPECT_THROW(writeDiligentFolder(tmp.path() / "x", bad), clps::Error);
  EXPECT_TRUE(fs::is_empty(tmp.path()));
  std::vector<float> v(6, 0.5f);
  EXPECT_THROW(writePng16(tmp.path() / "nope" / "a.png", v.data(), 2, 1, 3), std::exception);
  EXPECT_TRUE(fs::is_empty(tmp.path()));
}

TEST(DatasetIo, NpyRoundTrip) {
  TempDir tmp;
  std::vector<float> v(2 * 3 * 3);
  for (size_t i = 0; i < v.size(); ++i) v[i] = 0.5f * i - 1;
  writeNpy(tmp.path() / "n.npy", v, {2, 3, 3});
  std::vector<size_t> shape;
  EXPECT_EQ(readNpy(tmp.path() / "n.npy", shape), v);
  EXPECT_EQ(shape, (std::vector<size_t>{2, 3, 3}));
  EXPECT_EQ(fs::file_size(tmp.path() / "n.npy") % 64, (v.size() * 4) % 64);  // header padded to 64
}
