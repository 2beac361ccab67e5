// clps-infer --method unet4d and clps-train as a user runs them: a small model trained for two
// steps by clps-train, applied to a synthetic sphere by both evaluation paths; training on
// object folders; and the bad inputs (a model file of another kind, a truncated one, a
// checkpoint resumed with another configuration or other data, a folder with too few lights):
// exit 2 naming the file, nothing written.
// CLPS_TEST_LABEL_DEVICE
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "support/files.hpp"
#include "support/run_tool.hpp"

using clps::testing::readFile;
using clps::testing::runTool;
namespace fs = std::filesystem;

namespace {

// Trained once for every test of this file: w = 8, b = 3, f = 4, two steps on rendered data.
const fs::path& smallModelDir() {
  static const fs::path dir = [] {
    const fs::path d = clps::testing::freshTempDir("unet4d-model", false);
    const auto r = runTool("clps-train", "-o " + d.string() +
                                             " --w 8 --b 3 --f 4 --levels 2 --steps 2 --batch 4 --validation-samples 4"
                                             " --validate-every 2 --seed 5");
    EXPECT_EQ(r.exitCode, 0) << r.output;
    return d;
  }();
  return dir;
}

std::vector<float> readNpyFloats(const fs::path& p) {
  const std::string b = readFile(p);
  const size_t len = static_cast<uint8_t>(b[8]) | (static_cast<size_t>(static_cast<uint8_t>(b[9])) << 8);
  std::vector<float> v((b.size() - 10 - len) / 4);
  std::memcpy(v.data(), b.data() + 10 + len, v.size() * 4);
  return v;
}

}  // namespace

TEST(ClpsInferUnet4d, BothPathsGiveTheSameUnitNormalsInsideTheMask) {
  const fs::path model = smallModelDir() / "model.safetensors";
  ASSERT_TRUE(fs::exists(model));
  const fs::path tmp = clps::testing::freshTempDir("unet4d-infer");
  clps::testing::writeLambertianSphere(tmp / "sphere");
  const std::string common = (tmp / "sphere").string() + " --method unet4d --k-test 4 --model " + model.string();
  const auto fc = runTool("clps-infer", common + " -o " + (tmp / "fc").string() + " --tile 7");
  ASSERT_EQ(fc.exitCode, 0) << fc.output;
  EXPECT_NE(fc.err.find("K_test=4"), std::string::npos) << fc.output;
  const auto pp = runTool("clps-infer", common + " -o " + (tmp / "pp").string() + " --per-patch");
  ASSERT_EQ(pp.exitCode, 0) << pp.output;
  EXPECT_NE(pp.err.find("per-patch"), std::string::npos) << pp.output;

  const auto a = readNpyFloats(tmp / "fc" / "normal.npy"), b = readNpyFloats(tmp / "pp" / "normal.npy");
  ASSERT_EQ(a.size(), static_cast<size_t>(clps::testing::kSphereW * clps::testing::kSphereH * 3));
  ASSERT_EQ(a.size(), b.size());
  size_t inside = 0;
  double worst = 0;
  for (size_t i = 0; i < a.size(); i += 3) {
    const double len = std::sqrt(a[i] * a[i] + a[i + 1] * a[i + 1] + a[i + 2] * a[i + 2]);
    if (len == 0) continue;
    ++inside;
    EXPECT_NEAR(len, 1.0, 1e-4);
    double dot = 0;
    for (int k = 0; k < 3; ++k) dot += a[i + k] * b[i + k];
    worst = std::max(worst, std::acos(std::min(1.0, dot)) * 180 / M_PI);
  }
  EXPECT_GT(inside, 300u);
  // Quarter turns: the fully-convolutional path equals the per-patch one (forward tolerance).
  EXPECT_LT(worst, 0.05) << "degrees between the two paths";
  fs::remove_all(tmp);
}

// clps-eval with several K_test values: one pass, one output folder per value; --eval-stride
// scores the pixels on the grid only. clps-infer refuses several values.
TEST(ClpsEvalUnet4d, SeveralKTestValuesInOnePassAndAPixelStride) {
  const fs::path model = smallModelDir() / "model.safetensors";
  ASSERT_TRUE(fs::exists(model));
  const fs::path tmp = clps::testing::freshTempDir("unet4d-eval");
  const auto scene = runTool("clps-render", "scene " + (tmp / "root" / "sphere").string() +
                                                " --size 32 --lights 60 --shape sphere --seed 3");
  ASSERT_EQ(scene.exitCode, 0) << scene.output;
  const std::string root = (tmp / "root").string();
  const auto full = runTool("clps-eval", root + " -o " + (tmp / "lstsq").string());
  ASSERT_EQ(full.exitCode, 0) << full.output;
  const auto r = runTool("clps-eval", root + " --method unet4d --per-patch --k-test 1 4 --eval-stride 2 --model " +
                                          model.string() + " -o " + (tmp / "net").string());
  ASSERT_EQ(r.exitCode, 0) << r.output;
  EXPECT_NE(r.out.find("K_test 1"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("K_test 4"), std::string::npos) << r.out;
  const auto all = nlohmann::json::parse(readFile(tmp / "lstsq" / "eval.json"));
  const long long allPixels = all["objects"][0]["pixels"];
  for (int k : {1, 4}) {
    SCOPED_TRACE("K_test " + std::to_string(k));
    const auto j = nlohmann::json::parse(readFile(tmp / "net" / ("k_test_" + std::to_string(k)) / "eval.json"));
    EXPECT_EQ(j["k_test"], k);
    const long long scored = j["objects"][0]["pixels"];
    EXPECT_GT(scored, allPixels / 5);  // about a quarter of the pixels
    EXPECT_LT(scored, allPixels / 3);
    EXPECT_NE(j["objects"][0]["protocol"].get<std::string>().find("every 2nd row and column"), std::string::npos);
  }
  EXPECT_FALSE(fs::exists(tmp / "net" / "eval.json"));

  const auto infer = runTool("clps-infer", (tmp / "root" / "sphere").string() + " -o " + (tmp / "infer").string() +
                                               " --method unet4d --k-test 1 4 --model " + model.string());
  EXPECT_EQ(infer.exitCode, 2) << infer.output;
  EXPECT_NE(infer.err.find("one --k-test value"), std::string::npos) << infer.output;
  EXPECT_FALSE(fs::exists(tmp / "infer"));
  fs::remove_all(tmp);
}

TEST(ClpsInferUnet4d, BadModelFilesExitTwoNamingTheFileAndWriteNothing) {
  const fs::path model = smallModelDir() / "model.safetensors";
  ASSERT_TRUE(fs::exists(model));
  const fs::path tmp = clps::testing::freshTempDir("unet4d-bad");
  clps::testing::writeLambertianSphere(tmp / "sphere");
  const std::string bytes = readFile(model);
  std::ofstream(tmp / "truncated.safetensors", std::ios::binary) << bytes.substr(0, bytes.size() / 2);
  struct Case {
    std::string name, modelPath, expect;
  };
  const std::vector<Case> cases = {
      {"truncated", (tmp / "truncated.safetensors").string(), "truncated.safetensors"},
      {"not-a-model", CLPS_SOURCE_DIR "/tests/fixtures/numpy_sample.safetensors", "numpy_sample.safetensors"},
      {"missing", (tmp / "none.safetensors").string(), "none.safetensors: no such model file"},
  };
  for (const auto& c : cases) {
    SCOPED_TRACE(c.name);
    const fs::path out = tmp / (c.name + "-out");
    const auto r = runTool("clps-infer", (tmp / "sphere").string() + " -o " + out.string() + " --method unet4d --model " +
                                             c.modelPath);
    EXPECT_EQ(r.exitCode, 2) << r.output;
    EXPECT_NE(r.err.find(c.expect), std::string::npos) << r.output;
    EXPECT_FALSE(fs::exists(out));
  }
  fs::remove_all(tmp);
}

TEST(ClpsTrain, ResumingWithAnotherConfigurationExitsTwo) {
  const fs::path checkpoint = smallModelDir() / "checkpoint.safetensors";
  ASSERT_TRUE(fs::exists(checkpoint));
  const fs::path out = clps::testing::freshTempDir("unet4d-resume", false);
  const auto r = runTool("clps-train", "-o " + out.string() + " --resume " + checkpoint.string() + " --w 16 --steps 3");
  EXPECT_EQ(r.exitCode, 2) << r.output;
  EXPECT_NE(r.err.find("--w 16 differs from the checkpoint's 8"), std::string::npos) << r.output;
  EXPECT_NE(r.err.find("checkpoint.safetensors"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(out / "model.safetensors"));
}

// clps-train --evaluate takes the same --decoder as clps-infer and clps-eval: a bad name is a
// usage error before any work, with the same message.
TEST(ClpsTrain, EvaluateRejectsABadDecoderLikeTheOtherTools) {
  const fs::path model = smallModelDir() / "checkpoint.safetensors";
  ASSERT_TRUE(fs::exists(model));
  const auto bad = runTool("clps-train", "--evaluate " + model.string() + " --validation-samples 4 --decoder gauss");
  EXPECT_NE(bad.exitCode, 0);
  EXPECT_NE(bad.output.find("expected com or log-parabola"), std::string::npos) << bad.output;
  EXPECT_EQ(bad.output.find("validation mean angular error"), std::string::npos) << bad.output;
  const auto eval = runTool("clps-eval", smallModelDir().string() + " --method unet4d --decoder gauss");
  EXPECT_NE(eval.output.find("expected com or log-parabola"), std::string::npos) << eval.output;
  EXPECT_EQ(bad.exitCode, eval.exitCode) << "the same usage error, the same exit status";
  const auto ok = runTool("clps-train", "--evaluate " + model.string() + " --validation-samples 4 --decoder com");
  ASSERT_EQ(ok.exitCode, 0) << ok.output;
  EXPECT_NE(ok.output.find("decoder com"), std::string::npos) << ok.output;
}

TEST(ClpsTrain, TrainsOnObjectFoldersAndRejectsOnesWithTooFewLights) {
  const fs::path tmp = clps::testing::freshTempDir("train-data");
  for (const auto& [name, lights] : {std::pair<std::string, int>{"many", 60}, {"few", 6}}) {
    const auto r = runTool("clps-render", "scene " + (tmp / name).string() + " --size 32 --lights " +
                                              std::to_string(lights) + " --shape sphere --seed 3");
    ASSERT_EQ(r.exitCode, 0) << r.output;
  }
  const std::string small = " --w 8 --b 3 --f 4 --levels 2 --steps 2 --batch 4 --validation-samples 4 --validate-every 2";
  const auto ok = runTool("clps-train", "-o " + (tmp / "run").string() + " --data " + (tmp / "many").string() + small);
  ASSERT_EQ(ok.exitCode, 0) << ok.output;
  EXPECT_NE(ok.err.find("training data: 1 objects on disk"), std::string::npos) << ok.output;
  const std::string header = readFile(tmp / "run" / "model.safetensors").substr(8, 4096);
  EXPECT_NE(header.find("objects on disk"), std::string::npos) << "the data recipe names the source";

  const auto few = runTool("clps-train", "-o " + (tmp / "run-few").string() + " --data " + (tmp / "few").string() + small);
  EXPECT_EQ(few.exitCode, 2) << few.output;
  EXPECT_NE(few.err.find("6 lights, fewer than a training sample needs (8)"), std::string::npos) << few.output;
  EXPECT_FALSE(fs::exists(tmp / "run-few" / "model.safetensors"));

  // Resuming must keep the data source.
  const auto other = runTool("clps-train", "-o " + (tmp / "run").string() + " --resume " +
                                               (tmp / "run" / "checkpoint.safetensors").string() + " --steps 3");
  EXPECT_EQ(other.exitCode, 2) << other.output;
  EXPECT_NE(other.err.find("the training data differ from the checkpoint's"), std::string::npos) << other.output;
  fs::remove_all(tmp);
}

TEST(ClpsEvalUnet4d, DecoderOptionIsRecordedAndCheckedBeforeAnyWork) {
  const fs::path model = smallModelDir() / "model.safetensors";
  ASSERT_TRUE(fs::exists(model));
  const fs::path tmp = clps::testing::freshTempDir("unet4d-decoder");
  const auto scene = runTool("clps-render", "scene " + (tmp / "root" / "sphere").string() +
                                                " --size 24 --lights 60 --shape sphere --seed 4");
  ASSERT_EQ(scene.exitCode, 0) << scene.output;
  const std::string common = (tmp / "root").string() + " --method unet4d --k-test 1 --model " + model.string();
  // {option, output folder, recorded decoder}: without the option, the default (log-parabola).
  const std::vector<std::array<std::string, 3>> runs = {
      {" --decoder com", "com", "com"}, {" --decoder log-parabola", "lp", "log-parabola"}, {"", "default", "log-parabola"}};
  for (const auto& [option, folder, recorded] : runs) {
    const auto r = runTool("clps-eval", common + option + " -o " + (tmp / folder).string());
    ASSERT_EQ(r.exitCode, 0) << r.output;
    const auto j = nlohmann::json::parse(readFile(tmp / folder / "eval.json"));
    EXPECT_EQ(j["decoder"], recorded) << option;
  }
  const auto bad = runTool("clps-eval", common + " --decoder gauss -o " + (tmp / "bad").string());
  EXPECT_NE(bad.exitCode, 0);
  EXPECT_NE(bad.output.find("expected com or log-parabola"), std::string::npos) << bad.output;
  EXPECT_FALSE(fs::exists(tmp / "bad"));
  fs::remove_all(tmp);
}
