// clps-infer --method unet4d and clps-train as a user runs them: a small model trained for two
// steps by clps-train, applied to a synthetic sphere by both evaluation paths; training on
// object folders; and the bad inputs (a model file of another kind, a truncated one, a
// checkpoint resumed with another configuration or other data, a folder with too few lights):
// exit 2 naming the file, nothing written.
// CLPS_TEST_LABEL_DEVICE
#include <gtest/gtest.h>
#include <sys/stat.h>

#include <array>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <sstream>
#include <utility>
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

TEST(ClpsInferUNet4d, BothPathsGiveTheSameUnitNormalsInsideTheMask) {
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
TEST(ClpsEvalUNet4d, SeveralKTestValuesInOnePassAndAPixelStride) {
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

TEST(ClpsInferUNet4d, BadModelFilesExitTwoNamingTheFileAndWriteNothing) {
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

TEST(ClpsEvalUNet4d, DecoderOptionIsRecordedAndCheckedBeforeAnyWork) {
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

namespace {

// A copy of `from` with its safetensors header and data changed by `edit` (header JSON, data
// bytes after the header), written to `to`: crafted files with a valid structure.
// A safetensors file's JSON header and the bytes after it.
std::pair<nlohmann::json, std::string> readSafetensors(const fs::path& file) {
  const std::string b = readFile(file);
  uint64_t n = 0;
  std::memcpy(&n, b.data(), 8);
  return {nlohmann::json::parse(b.substr(8, n)), b.substr(8 + n)};
}

void rewriteSafetensors(const fs::path& from, const fs::path& to,
                        const std::function<void(nlohmann::json&, std::string&)>& edit) {
  auto [header, data] = readSafetensors(from);
  edit(header, data);
  std::string text = header.dump();
  text.append((8 - text.size() % 8) % 8, ' ');
  const uint64_t len = text.size();
  std::string out(8, '\0');
  std::memcpy(out.data(), &len, 8);
  std::ofstream(to, std::ios::binary) << out << text << data;
}

// A copy of the checkpoint `from` at `to` with its training_state (JSON in the header's
// metadata) changed by `edit`.
void rewriteTrainingState(const fs::path& from, const fs::path& to, const std::function<void(nlohmann::json&)>& edit) {
  rewriteSafetensors(from, to, [&](nlohmann::json& h, std::string&) {
    auto st = nlohmann::json::parse(h["__metadata__"]["training_state"].get<std::string>());
    edit(st);
    h["__metadata__"]["training_state"] = st.dump();
  });
}

// Resuming from a copy of `checkpoint` whose training_state `edit` changed (tmp/bad.safetensors,
// left for the caller) exits 2 with `message` and writes no model.
void expectTamperedResumeRefused(const fs::path& checkpoint, const fs::path& tmp,
                                 const std::function<void(nlohmann::json&)>& edit, const std::string& args,
                                 const std::string& message) {
  SCOPED_TRACE(message);
  rewriteTrainingState(checkpoint, tmp / "bad.safetensors", edit);
  const auto bad = runTool("clps-train", "-o " + (tmp / "resumed").string() + " --resume " +
                                             (tmp / "bad.safetensors").string() + " " + args);
  EXPECT_EQ(bad.exitCode, 2) << bad.output;
  EXPECT_NE(bad.err.find(message), std::string::npos) << bad.output;
  EXPECT_FALSE(fs::exists(tmp / "resumed" / "model.safetensors"));
}

// Sets every float of the tensors whose name starts with `prefix` to `value`.
void fillTensors(nlohmann::json& header, std::string& data, const std::string& prefix, float value) {
  for (const auto& [name, t] : header.items()) {
    if (name.rfind(prefix, 0) != 0) continue;
    const size_t begin = t["data_offsets"][0], end = t["data_offsets"][1];
    for (size_t at = begin; at < end; at += 4) std::memcpy(&data[at], &value, 4);
  }
}

}  // namespace

// A model file with a valid header but NaN, zero or corrupted weights gave
// every normal (-0.707, -0.707, 0), exit 0. --model a FIFO hung, a folder was
// "truncated safetensors file: 0 bytes". A configuration with f = 2^28 ended in
// std::vector's length error.
TEST(ClpsInferUNet4d, BrokenWeightsAndAbsurdConfigurationsAreRefused) {
  const fs::path model = smallModelDir() / "model.safetensors";
  ASSERT_TRUE(fs::exists(model));
  const fs::path tmp = clps::testing::freshTempDir("unet4d-broken");
  clps::testing::writeLambertianSphere(tmp / "sphere");
  rewriteSafetensors(model, tmp / "nan.safetensors", [](nlohmann::json& h, std::string& d) { fillTensors(h, d, "weights/", NAN); });
  rewriteSafetensors(model, tmp / "zero.safetensors", [](nlohmann::json& h, std::string& d) { fillTensors(h, d, "weights/enc1_conv2", 0.0f); });
  // Finite but absurd: every weight 1e30 overflows the forward pass to infinity.
  rewriteSafetensors(model, tmp / "huge.safetensors", [](nlohmann::json& h, std::string& d) { fillTensors(h, d, "weights/", 1e30f); });
  rewriteSafetensors(model, tmp / "f.safetensors", [](nlohmann::json& h, std::string&) {
    auto config = nlohmann::json::parse(h["__metadata__"]["config"].get<std::string>());
    config["f"] = 1 << 28;
    h["__metadata__"]["config"] = config.dump();
  });
  fs::create_directory(tmp / "folder.safetensors");
  ASSERT_EQ(mkfifo((tmp / "fifo.safetensors").c_str(), 0600), 0);
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"nan", "holds a NaN or infinity"},
      {"zero", "\"weights/enc1_conv2\" is all zero"},
      {"huge", "unet4d: the model's heat-map"},  // overflowed: not finite, or flat after the ReLUs
      {"f", "f must be 1 to 1024, got 268435456"},
      {"folder", "folder.safetensors: cannot read (a folder)"},
      {"fifo", "fifo.safetensors: cannot read (a FIFO)"},
  };
  for (const auto& [name, expect] : cases) {
    SCOPED_TRACE(name);
    const fs::path out = tmp / ("out-" + name);
    const auto r = runTool("clps-infer", (tmp / "sphere").string() + " -o " + out.string() + " --method unet4d --k-test 1 --model " +
                                             (tmp / (name + ".safetensors")).string(),
                           "timeout 120 ");
    EXPECT_EQ(r.exitCode, 2) << r.output;
    EXPECT_NE(r.err.find(expect), std::string::npos) << r.output;
    EXPECT_FALSE(fs::exists(out));
  }
  fs::remove_all(tmp);
}

// A checkpoint whose training_state.batch is a string ended as an internal error.
// clps-train -o into a folder holding a run silently replaced it.
TEST(ClpsTrain, RefusesAFolderHoldingARunAndCheckpointFieldsOfTheWrongType) {
  const fs::path tmp = clps::testing::freshTempDir("train-guard");
  const fs::path run = smallModelDir();
  ASSERT_TRUE(fs::exists(run / "checkpoint.safetensors"));
  fs::copy(run, tmp / "run", fs::copy_options::recursive);
  const std::string log = readFile(tmp / "run" / "log.csv");
  const std::string small = " --w 8 --b 3 --f 4 --levels 2 --steps 1 --batch 4 --validation-samples 4";
  const auto again = runTool("clps-train", "-o " + (tmp / "run").string() + small);
  EXPECT_EQ(again.exitCode, 2) << again.output;
  EXPECT_NE(again.err.find("already holds a training run"), std::string::npos) << again.output;
  EXPECT_NE(again.err.find("--overwrite"), std::string::npos) << again.output;
  EXPECT_EQ(readFile(tmp / "run" / "log.csv"), log) << "the old run is untouched";
  const auto fresh = runTool("clps-train", "-o " + (tmp / "run").string() + small + " --overwrite");
  EXPECT_EQ(fresh.exitCode, 0) << fresh.output;

  expectTamperedResumeRefused(run / "checkpoint.safetensors", tmp, [](nlohmann::json& st) { st["batch"] = "four"; },
                              "--steps 3", "training_state.batch is not an integer");
  fs::remove_all(tmp);
}

// A resume that does not name the schedule continues the checkpoint's (before, it silently fell
// back to --lr's default, 1e-3); each option given replaces its part, --lr-decay-from included.
TEST(ClpsTrain, ResumeKeepsTheCheckpointsScheduleUnlessAnOptionReplacesIt) {
  const fs::path tmp = clps::testing::freshTempDir("train-schedule");
  const fs::path run = tmp / "run";
  const std::string small = " --w 8 --b 3 --f 4 --levels 2 --batch 2 --validation-samples 2 --log-every 1";
  const auto first = runTool("clps-train", "-o " + run.string() + small + " --steps 2 --lr 2e-4 --lr-decay 0.5 --lr-every 2");
  ASSERT_EQ(first.exitCode, 0) << first.output;
  const std::string resume = "-o " + run.string() + " --resume " + (run / "checkpoint.safetensors").string() +
                             " --validation-samples 2 --log-every 1";
  const auto kept = runTool("clps-train", resume + " --steps 4");
  ASSERT_EQ(kept.exitCode, 0) << kept.output;
  EXPECT_NE(kept.err.find("learning rate: 0.0002 x 0.5 per 2 samples; now 5e-05"), std::string::npos) << kept.output;
  const auto held = runTool("clps-train", resume + " --steps 6 --lr-decay-from 8");
  ASSERT_EQ(held.exitCode, 0) << held.output;
  // log.csv: step,samples,elapsed_s,lr,... ; the rate of each step as it was applied.
  std::vector<std::string> rates;
  std::istringstream lines(readFile(run / "log.csv"));
  std::string line;
  std::getline(lines, line);
  while (std::getline(lines, line)) {
    std::istringstream fields(line);
    std::string f;
    for (int i = 0; i < 4; ++i) std::getline(fields, f, ',');
    rates.push_back(f);
  }
  const std::vector<std::string> expected = {"2.0000e-04", "1.0000e-04", "5.0000e-05", "2.5000e-05", "2.0000e-04", "1.0000e-04"};
  EXPECT_EQ(rates, expected);

  expectTamperedResumeRefused(run / "checkpoint.safetensors", tmp,
                              [](nlohmann::json& st) { st["schedule"]["decay"] = 2; }, "--steps 8",
                              "bad.safetensors: training_state.schedule.decay is not a number in (0, 1] (2)");
  const auto given = runTool("clps-train", "-o " + (tmp / "resumed").string() + " --resume " + (tmp / "bad.safetensors").string() +
                                               " --steps 7 --lr-decay 0.5 --validation-samples 2");
  EXPECT_EQ(given.exitCode, 0) << "the option replaces the bad field: " << given.output;
  fs::remove_all(tmp);
}

// The recipe of a model file's training data (its data_recipe), from its header.
nlohmann::json dataRecipeOf(const fs::path& model) {
  return nlohmann::json::parse(readSafetensors(model).first["__metadata__"]["data_recipe"].get<std::string>());
}

// --weight-average: a resume without the option continues the checkpoint's average (its decay and
// update count in training_state); one that asks for another decay exits 2 naming both.
TEST(ClpsTrain, AResumeContinuesTheCheckpointsWeightAverage) {
  const fs::path tmp = clps::testing::freshTempDir("train-average");
  const fs::path run = tmp / "run";
  const std::string small = " --w 8 --b 3 --f 4 --levels 2 --batch 2 --validation-samples 2";
  const auto first = runTool("clps-train", "-o " + run.string() + small + " --steps 2 --weight-average 0.9");
  ASSERT_EQ(first.exitCode, 0) << first.output;
  const std::string resume = "-o " + run.string() + " --resume " + (run / "checkpoint.safetensors").string() +
                             " --validation-samples 2";
  const auto kept = runTool("clps-train", resume + " --steps 3");
  ASSERT_EQ(kept.exitCode, 0) << kept.output;
  const auto header = readSafetensors(run / "checkpoint.safetensors").first;
  const auto state = nlohmann::json::parse(header["__metadata__"]["training_state"].get<std::string>());
  EXPECT_EQ(state["weight_average"]["decay"], 0.9);
  EXPECT_EQ(state["weight_average"]["updates"], 3);
  EXPECT_EQ(state["weight_average"]["warm_up"], true) << "an average of Glorot-uniform weights warms up";
  EXPECT_TRUE(header.contains("average/conv1_obs") && header.contains("average/final_1x1"))
      << "the checkpoint holds the average's tensors";
  const auto other = runTool("clps-train", resume + " --steps 4 --weight-average 0.5");
  EXPECT_EQ(other.exitCode, 2) << other.output;
  EXPECT_NE(other.err.find("with a weight average of decay 0.900000, this run asks for decay 0.500000"), std::string::npos)
      << other.output;
  // A checkpoint whose average would never move (decay 1) is refused naming the file and field.
  expectTamperedResumeRefused(run / "checkpoint.safetensors", tmp,
                              [](nlohmann::json& st) { st["weight_average"]["decay"] = 1; },
                              "--steps 4 --validation-samples 2",
                              "bad.safetensors: training_state.weight_average.decay is not a number in (0, 1) (1)");
  fs::remove_all(tmp);
}

// --recipe trains on another recipe, recorded in the model; its resume continues on it without
// --recipe (before, a resume was refused unless the recipe was the renderer's defaults); a bad
// recipe file exits 2 naming the file and the key, before anything is written.
TEST(ClpsTrain, ARecipeFileChangesTheTrainingDataAndItsResumeKeepsIt) {
  const fs::path tmp = clps::testing::freshTempDir("train-recipe");
  const fs::path run = tmp / "run", recipe = tmp / "dense.json";
  std::ofstream(recipe) << R"({"augmentation": {"sparse_chance": 0, "one_sided_chance": 0}, "eight_bit_chance": 0.25})";
  const std::string small = " --w 8 --b 3 --f 4 --levels 2 --batch 2 --validation-samples 2";
  const auto first = runTool("clps-train", "-o " + run.string() + small + " --steps 2 --recipe " + recipe.string());
  ASSERT_EQ(first.exitCode, 0) << first.output;
  const auto stored = dataRecipeOf(run / "model.safetensors");
  EXPECT_EQ(stored["augmentation"]["sparse_chance"], 0.0);
  EXPECT_EQ(stored["augmentation"]["one_sided_chance"], 0.0);
  EXPECT_EQ(stored["augmentation"]["clustered_chance"], 0.1) << "a key the file does not name keeps its default";
  EXPECT_EQ(stored["eight_bit_chance"], 0.25);
  const std::string resume = "-o " + run.string() + " --resume " + (run / "checkpoint.safetensors").string() +
                             " --validation-samples 2";
  const auto resumed = runTool("clps-train", resume + " --steps 3");
  ASSERT_EQ(resumed.exitCode, 0) << resumed.output;
  EXPECT_EQ(dataRecipeOf(run / "model.safetensors"), stored);
  const auto both = runTool("clps-train", resume + " --steps 4 --recipe " + recipe.string());
  EXPECT_EQ(both.exitCode, 2) << both.output;
  EXPECT_NE(both.err.find("--recipe: a resume continues on its checkpoint's recipe"), std::string::npos) << both.output;

  std::ofstream(tmp / "typo.json") << R"({"augmentation": {"sparse_chanse": 0}})";
  std::ofstream(tmp / "text.json") << "sparse_chance = 0";
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"typo.json", "typo.json: recipe key 'augmentation.sparse_chanse' is unknown"},
      {"text.json", "text.json: not JSON"},
      {"missing.json", "missing.json: cannot read (missing)"}};
  for (const auto& [file, expected] : cases) {
    const fs::path out = tmp / ("out-" + file);
    const auto r = runTool("clps-train", "-o " + out.string() + small + " --steps 2 --recipe " + (tmp / file).string());
    EXPECT_EQ(r.exitCode, 2) << file << ": " << r.output;
    EXPECT_NE(r.err.find(expected), std::string::npos) << r.output;
    EXPECT_FALSE(fs::exists(out)) << file << ": the run began before its recipe was refused";
  }
  fs::remove_all(tmp);
}

// Nonsense training values were accepted (--lr -1 failed later as "training diverged",
// --lr-decay -1 flipped the rate's sign), and clps-train's other options likewise. All fail while parsing,
// before any device work.
TEST(ClpsTrain, NonsenseTrainingValuesExitTwoNamingTheOption) {
  const fs::path out = clps::testing::freshTempDir("train-options", false);
  const std::string o = "-o " + out.string() + " --steps 1 ";
  const std::vector<std::pair<std::string, std::string>> cases = {
      {"--lr -1", "--lr: must be a positive number, got -1"},
      {"--lr nan", "--lr: must be a positive number, got nan"},
      {"--lr-decay -1", "--lr-decay: must be a number in (0, 1], got -1"},
      {"--steps -5", "--steps: must be a positive integer, got -5"},
      {"--validate-every -1", "--validate-every: must be an integer >= 0, got -1"},
      {"--batch 0", "--batch: must be an integer from 1 to 1048576, got 0"},
      {"--batch eight", "--batch: not a number: 'eight'"},
      {"--checkpoint-minutes 0", "--checkpoint-minutes: must be a positive number, got 0"},
      {"--data-threads 0", "--data-threads: must be an integer from 1 to 1024, got 0"},
      {"--hours -1", "--hours: must be a positive number, got -1"},
      {"--weight-average 1", "--weight-average: must be a number in [0, 0.999999], got 1"},
      {"--seed -1", "--seed: must be an integer >= 0, got -1"},  // it wrapped to 2^64 - 1
  };
  for (const auto& [args, expect] : cases) {
    SCOPED_TRACE(args);
    const auto r = runTool("clps-train", o + args);
    EXPECT_EQ(r.exitCode, 2) << r.output;
    EXPECT_NE(r.err.find(expect), std::string::npos) << r.output;
    EXPECT_FALSE(fs::exists(out));
  }
}

namespace {

// log.csv's rows without the columns of time (elapsed_s, samples_per_s): step, samples, lr, loss,
// val_error_deg, what a run computes.
std::vector<std::string> computedLogRows(const fs::path& log) {
  std::vector<std::string> rows;
  std::istringstream lines(readFile(log));
  std::string line;
  std::getline(lines, line);
  while (std::getline(lines, line)) {
    std::istringstream fields(line);
    std::string f, row;
    for (int i = 0; std::getline(fields, f, ','); ++i)
      if (i != 2 && i != 5) row += f + ",";
    rows.push_back(row);
  }
  return rows;
}

}  // namespace

// A checkpoint resumed into another run's folder would replace that run's checkpoint and mix the
// two logs: refused unless the folder is empty or new, or --overwrite is given, which removes the
// other run's files (curves.png and snapshots/ too) before the resumed run writes its own.
TEST(ClpsTrain, AResumeIntoAnotherRunsFolderIsRefusedUnlessOverwritten) {
  const fs::path tmp = clps::testing::freshTempDir("train-other-folder");
  const std::string small = " --w 8 --b 3 --f 4 --levels 2 --batch 2 --validation-samples 2 --log-every 1";
  const fs::path a = tmp / "a", b = tmp / "b";
  ASSERT_EQ(runTool("clps-train", "-o " + a.string() + small + " --steps 1").exitCode, 0);
  ASSERT_EQ(runTool("clps-train", "-o " + b.string() + small + " --steps 1 --seed 9 --plot --snapshot-every 1").exitCode, 0);
  ASSERT_TRUE(fs::exists(b / "curves.png") && fs::exists(b / "snapshots"));
  const std::string log = readFile(b / "log.csv"), checkpoint = readFile(b / "checkpoint.safetensors");
  const std::string resumeA = " --resume " + (a / "checkpoint.safetensors").string() + " --steps 2";
  const auto refused = runTool("clps-train", "-o " + b.string() + resumeA);
  EXPECT_EQ(refused.exitCode, 2) << refused.output;
  EXPECT_NE(refused.err.find(b.string() + " already holds a training run"), std::string::npos) << refused.err;
  EXPECT_NE(refused.err.find("--overwrite"), std::string::npos) << refused.err;
  EXPECT_EQ(readFile(b / "log.csv"), log);
  EXPECT_EQ(readFile(b / "checkpoint.safetensors"), checkpoint);
  // Into a new folder: fine, with a log of its own steps.
  const auto fresh = runTool("clps-train", "-o " + (tmp / "c").string() + resumeA);
  ASSERT_EQ(fresh.exitCode, 0) << fresh.output;
  // --overwrite: b holds the resumed run alone.
  const auto replaced = runTool("clps-train", "-o " + b.string() + resumeA + " --overwrite");
  ASSERT_EQ(replaced.exitCode, 0) << replaced.output;
  EXPECT_FALSE(fs::exists(b / "curves.png"));
  EXPECT_FALSE(fs::exists(b / "snapshots"));
  EXPECT_EQ(computedLogRows(b / "log.csv"), computedLogRows(tmp / "c" / "log.csv"));
  fs::remove_all(tmp);
}

// --overwrite starts afresh: the earlier run's curves.png and snapshots/ do not stay beside the
// new run's files.
TEST(ClpsTrain, OverwriteRemovesTheEarlierRunsFiles) {
  const fs::path tmp = clps::testing::freshTempDir("train-overwrite");
  const std::string small = " --w 8 --b 3 --f 4 --levels 2 --batch 2 --validation-samples 2 --steps 1 -o " + (tmp / "run").string();
  ASSERT_EQ(runTool("clps-train", small + " --plot --snapshot-every 1").exitCode, 0);
  ASSERT_TRUE(fs::exists(tmp / "run" / "curves.png") && fs::exists(tmp / "run" / "snapshots"));
  std::ofstream(tmp / "run" / "notes.txt") << "the user's";
  const auto r = runTool("clps-train", small + " --overwrite");
  ASSERT_EQ(r.exitCode, 0) << r.output;
  EXPECT_FALSE(fs::exists(tmp / "run" / "curves.png"));
  EXPECT_FALSE(fs::exists(tmp / "run" / "snapshots"));
  EXPECT_TRUE(fs::exists(tmp / "run" / "model.safetensors"));
  EXPECT_EQ(readFile(tmp / "run" / "notes.txt"), "the user's");  // only the run's own names are removed
  fs::remove_all(tmp);
}

// A resume as the tool prints it (--resume and the folder, no other options) computes what the
// uninterrupted run computes: the same validation set, validations at the same steps, the same
// log rows (it validated on the default 512 samples instead of the run's own).
TEST(ClpsTrain, AResumeRestoresTheRunsValidationAndLogSettings) {
  const fs::path tmp = clps::testing::freshTempDir("train-resume-settings");
  const std::string small = " --w 8 --b 3 --f 4 --levels 2 --batch 2 --validation-samples 3 --validate-every 1 --log-every 1";
  ASSERT_EQ(runTool("clps-train", "-o " + (tmp / "whole").string() + small + " --steps 3").exitCode, 0);
  ASSERT_EQ(runTool("clps-train", "-o " + (tmp / "part").string() + small + " --steps 1").exitCode, 0);
  const std::string resume = "-o " + (tmp / "part").string() + " --resume " + (tmp / "part" / "checkpoint.safetensors").string();
  const auto r = runTool("clps-train", resume + " --steps 3");
  ASSERT_EQ(r.exitCode, 0) << r.output;
  EXPECT_EQ(computedLogRows(tmp / "part" / "log.csv"), computedLogRows(tmp / "whole" / "log.csv"));
  // Another validation set would make the curve a mix of two: refused, naming both sizes.
  const auto other = runTool("clps-train", resume + " --steps 4 --validation-samples 5");
  EXPECT_EQ(other.exitCode, 2) << other.output;
  EXPECT_NE(other.err.find("--validation-samples 5 differs from the checkpoint's 3"), std::string::npos) << other.err;
  fs::remove_all(tmp);
}
