// The safetensors reader and writer (src/nn/safetensors.cpp): round trips, a file written by
// numpy (tests/fixtures/numpy_sample.safetensors, tools/golden/make_numpy_sample.py), and clear
// errors on truncated and corrupt files.
#include "clps/nn/safetensors.hpp"

#include <gtest/gtest.h>

#include <unistd.h>

#include <cstring>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "clps/runtime/error.hpp"
#include "support/errors.hpp"

using namespace clps;
using namespace clps::nn;
namespace fs = std::filesystem;

namespace {

const fs::path kNumpySample = fs::path(CLPS_SOURCE_DIR) / "tests/fixtures/numpy_sample.safetensors";

// Builds a file from a header JSON and a data buffer, for corrupt-file tests.
std::string rawFile(const std::string& header, const std::string& data) {
  const uint64_t n = header.size();
  std::string out(8, '\0');
  std::memcpy(out.data(), &n, 8);
  return out + header + data;
}

// Expects parse() to throw clps::Error naming the file and containing every fragment.
void expectError(const std::string& bytes, std::initializer_list<std::string> fragments) {
  std::vector<std::string> parts = {"bad.safetensors"};
  parts.insert(parts.end(), fragments);
  clps::testing::expectErrorContaining([&] { SafetensorsFile::parse(bytes, "bad.safetensors"); }, parts);
}

fs::path tempPath(const std::string& name) {
  return fs::temp_directory_path() / ("clps-st-" + std::to_string(getpid()) + "-" + name);
}

}  // namespace

TEST(Safetensors, RoundTripsTensorsAndMetadata) {
  SafetensorsWriter w;
  w.setMetadata("config", R"({"w": 8})");
  w.setMetadata("step", "3");
  const std::vector<float> a = {1.5f, -2.0f, 3.0e-8f, 4.0f, 5.0f, 6.0f};
  w.add("layer/a", {2, 3}, a);
  w.addF64("b", {3}, {0.1, 0.2, 0.3});
  w.add("scalar", {}, {7.0f});
  const fs::path p = tempPath("roundtrip.safetensors");
  w.write(p);
  const auto f = SafetensorsFile::read(p);
  EXPECT_EQ(f.names(), (std::vector<std::string>{"b", "layer/a", "scalar"}));
  EXPECT_EQ(f.metadata("config"), R"({"w": 8})");
  EXPECT_EQ(f.metadata("step"), "3");
  EXPECT_EQ(f.floats("layer/a", {2, 3}), a);
  EXPECT_EQ(f.info("layer/a").dtype, SafetensorsDType::F32);
  EXPECT_EQ(f.info("b").dtype, SafetensorsDType::F64);
  EXPECT_EQ(f.doubles("b"), (std::vector<double>{0.1, 0.2, 0.3}));
  EXPECT_EQ(f.floats("b"), (std::vector<float>{0.1f, 0.2f, 0.3f}));
  EXPECT_EQ(f.floats("scalar", {}), std::vector<float>{7.0f});
  // Header padded to 8 bytes: the data buffer starts aligned.
  std::ifstream in(p, std::ios::binary);
  uint64_t n = 0;
  in.read(reinterpret_cast<char*>(&n), 8);
  EXPECT_EQ(n % 8, 0u);
  fs::remove(p);
}

TEST(Safetensors, ReadsAFileWrittenByNumpy) {
  const auto f = SafetensorsFile::read(kNumpySample);
  EXPECT_EQ(f.metadata("writer"), "numpy");
  std::vector<float> m(12);
  for (int i = 0; i < 12; ++i) m[i] = i * 0.5f - 1.0f;
  EXPECT_EQ(f.floats("matrix_f32", {3, 4}), m);
  const auto cube = f.doubles("cube_f64", {2, 3, 4});
  ASSERT_EQ(cube.size(), 24u);
  for (int i = 0; i < 24; ++i) EXPECT_EQ(cube[i], i / 7.0);
  EXPECT_EQ(f.floats("cube_f64")[5], static_cast<float>(5 / 7.0));
  EXPECT_EQ(f.floats("scalar_f32", {}), std::vector<float>{3.25f});
  EXPECT_TRUE(f.floats("empty_f32", {0, 5}).empty());
}

TEST(Safetensors, ShapeMismatchAndMissingTensorNameTheFileAndTheTensor) {
  const auto f = SafetensorsFile::read(kNumpySample);
  try {
    f.floats("matrix_f32", {4, 3});
    FAIL();
  } catch (const clps::Error& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("numpy_sample.safetensors"), std::string::npos) << what;
    EXPECT_NE(what.find("matrix_f32"), std::string::npos) << what;
    EXPECT_NE(what.find("[3, 4]"), std::string::npos) << what;
    EXPECT_NE(what.find("[4, 3]"), std::string::npos) << what;
  }
  try {
    f.floats("no_such_tensor");
    FAIL();
  } catch (const clps::Error& e) {
    EXPECT_NE(std::string(e.what()).find("no_such_tensor"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("numpy_sample.safetensors"), std::string::npos) << e.what();
  }
  EXPECT_THROW(f.metadata("absent"), clps::Error);
  EXPECT_THROW(SafetensorsFile::read("/nonexistent/x.safetensors"), clps::Error);
}

TEST(Safetensors, EveryTruncationIsAnError) {
  std::ifstream in(kNumpySample, std::ios::binary);
  const std::string whole((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  ASSERT_GT(whole.size(), 100u);
  for (size_t cut = 0; cut < whole.size(); ++cut) {
    SCOPED_TRACE("cut at " + std::to_string(cut));
    EXPECT_THROW(SafetensorsFile::parse(whole.substr(0, cut), "cut.safetensors"), clps::Error);
  }
  expectError(whole.substr(0, 5), {"truncated"});
  expectError(whole.substr(0, 100), {"truncated"});
  expectError(whole.substr(0, whole.size() - 1), {"out of range"});
}

TEST(Safetensors, CorruptHeadersAreClearErrors) {
  const std::string d8(8, '\0');
  expectError(rawFile("not json at all", ""), {"not JSON"});
  expectError(rawFile("[1, 2]", ""), {"not a JSON object"});
  std::string huge(8, '\xff');
  expectError(huge + "{}", {"header length"});
  expectError(rawFile(R"({"t": {"dtype": "I8", "shape": [8], "data_offsets": [0, 8]}})", d8), {"\"t\"", "dtype"});
  expectError(rawFile(R"({"t": {"dtype": "F32", "shape": [2], "data_offsets": [0, 16]}})", d8), {"\"t\"", "out of range"});
  expectError(rawFile(R"({"t": {"dtype": "F32", "shape": [3], "data_offsets": [0, 8]}})", d8), {"\"t\"", "needs 12 bytes"});
  expectError(rawFile(R"({"t": {"dtype": "F32", "shape": [-2], "data_offsets": [0, 8]}})", d8), {"\"t\"", "negative"});
  expectError(rawFile(R"({"t": {"dtype": "F32", "shape": [2]}})", d8), {"\"t\"", "data_offsets"});
  expectError(rawFile(R"({"t": {"dtype": "F32", "shape": [2], "data_offsets": [8, 0]}})", d8), {"\"t\"", "end before begin"});
  expectError(rawFile(R"({"a": {"dtype": "F32", "shape": [2], "data_offsets": [0, 8]},)"
                      R"( "b": {"dtype": "F32", "shape": [1], "data_offsets": [4, 8]}})",
                      d8),
              {"overlap"});
  expectError(rawFile(R"({"a": {"dtype": "F32", "shape": [1], "data_offsets": [4, 8]}})", d8), {"\"a\"", "hole"});
  expectError(rawFile(R"({"a": {"dtype": "F32", "shape": [1], "data_offsets": [0, 4]}})", d8), {"cover"});
  expectError(rawFile(R"({"__metadata__": {"k": 3}})", ""), {"metadata", "\"k\""});
}

TEST(Safetensors, WriterRejectsBadTensorsAndLeavesNothingHalfWritten) {
  SafetensorsWriter w;
  EXPECT_THROW(w.add("x", {2, 2}, std::vector<float>(3)), clps::Error);
  w.add("x", {1}, {1.0f});
  EXPECT_THROW(w.add("x", {1}, {1.0f}), clps::Error);
  EXPECT_THROW(w.add("__metadata__", {1}, {1.0f}), clps::Error);
  const fs::path dir = tempPath("no-such-dir");
  EXPECT_THROW(w.write(dir / "x.safetensors"), clps::Error);
  EXPECT_FALSE(fs::exists(dir / "x.safetensors"));
  // Overwriting an existing file replaces it whole.
  const fs::path p = tempPath("replace.safetensors");
  w.write(p);
  SafetensorsWriter w2;
  w2.add("y", {2}, {1.0f, 2.0f});
  w2.write(p);
  EXPECT_EQ(SafetensorsFile::read(p).names(), std::vector<std::string>{"y"});
  fs::remove(p);
}
