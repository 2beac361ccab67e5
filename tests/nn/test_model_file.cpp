// The model weights file: round trip, configuration checks, damaged files.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>

#include "clps/nn/model_file.hpp"
#include "clps/nn/safetensors.hpp"
#include "clps/runtime/error.hpp"

using namespace clps::nn;
namespace fs = std::filesystem;

namespace {
struct TempDir {
  fs::path path = fs::temp_directory_path() / ("clps-model-file-" + std::to_string(getpid()));
  TempDir() { fs::create_directories(path); }
  ~TempDir() { fs::remove_all(path); }
};

ModelFile smallModel() {
  ModelFile m;
  m.config.w = 16;
  m.config.f = 4;
  m.weights = glorotUniformInit(m.config, 5);
  m.step = 1234;
  m.samplesSeen = 1234 * 128;
  m.dataRecipe = {{"renderer", "test"}};
  return m;
}

std::string errorOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const clps::Error& e) {
    return e.what();
  }
  return "";
}
}  // namespace

TEST(ModelFile, RoundTripWithAndWithoutOptimiserStateAndWeightAverage) {
  TempDir dir;
  ModelFile m = smallModel();
  m.save(dir.path / "a.safetensors");
  ModelFile a = ModelFile::load(dir.path / "a.safetensors");
  EXPECT_EQ(a.config, m.config);
  EXPECT_EQ(a.weights, m.weights);
  EXPECT_FALSE(a.optimiserState.has_value());
  EXPECT_EQ(a.step, 1234);
  EXPECT_EQ(a.samplesSeen, 1234 * 128);
  EXPECT_EQ(a.dataRecipe["renderer"], "test");

  m.optimiserState = std::vector<float>(m.weights.size(), 0.25f);
  m.trainingState = {{"lr", 0.001}};
  m.save(dir.path / "b.safetensors");
  ModelFile b = ModelFile::load(dir.path / "b.safetensors", &m.config);
  ASSERT_TRUE(b.optimiserState.has_value());
  EXPECT_EQ(*b.optimiserState, *m.optimiserState);
  EXPECT_EQ(b.trainingState["lr"], 0.001);
  EXPECT_FALSE(b.averageWeights.has_value());

  // A checkpoint of a run with a weight average: the average beside the weights; one that is not
  // finite is refused, naming the tensor.
  m.averageWeights = std::vector<float>(m.weights.size(), -0.5f);
  m.save(dir.path / "c.safetensors");
  ModelFile c = ModelFile::load(dir.path / "c.safetensors", &m.config);
  ASSERT_TRUE(c.averageWeights.has_value());
  EXPECT_EQ(*c.averageWeights, *m.averageWeights);
  EXPECT_EQ(c.weights, m.weights);
  (*m.averageWeights)[3] = std::nanf("");
  m.save(dir.path / "d.safetensors");
  const std::string msg = errorOf([&] { ModelFile::load(dir.path / "d.safetensors"); });
  EXPECT_NE(msg.find("d.safetensors"), std::string::npos) << msg;
  EXPECT_NE(msg.find("\"average/"), std::string::npos) << msg;
  m.averageWeights->pop_back();
  EXPECT_NE(errorOf([&] { m.save(dir.path / "e.safetensors"); }).find("e.safetensors"), std::string::npos);
  EXPECT_FALSE(std::filesystem::exists(dir.path / "e.safetensors"));
}

TEST(ModelFile, ReadableAsPlainSafetensors) {
  TempDir dir;
  smallModel().save(dir.path / "m.safetensors");
  const auto f = SafetensorsFile::read(dir.path / "m.safetensors");
  EXPECT_EQ(f.metadata("format"), "clps-model");
  EXPECT_EQ(f.info("weights/conv1_obs").shape, (std::vector<int64_t>{3, 3, 1, 4}));
}

TEST(ModelFile, AnotherConfigurationIsAClearError) {
  TempDir dir;
  const auto path = dir.path / "m.safetensors";
  smallModel().save(path);
  ModelConfig other;  // w = 48, f = 16
  const std::string msg = errorOf([&] { ModelFile::load(path, &other); });
  EXPECT_NE(msg.find(path.string()), std::string::npos) << msg;
  EXPECT_NE(msg.find("w=16"), std::string::npos) << msg;
  EXPECT_NE(msg.find("w=48"), std::string::npos) << msg;
}

TEST(ModelFile, TruncatedOrForeignFilesAreClearErrors) {
  TempDir dir;
  const auto path = dir.path / "m.safetensors";
  smallModel().save(path);
  const auto size = fs::file_size(path);
  fs::resize_file(path, size / 2);
  const std::string truncated = errorOf([&] { ModelFile::load(path); });
  EXPECT_NE(truncated.find(path.string()), std::string::npos) << truncated;

  SafetensorsWriter foreign;
  foreign.add("x", {2}, std::vector<float>{1, 2});
  foreign.write(dir.path / "foreign.safetensors");
  const std::string notModel = errorOf([&] { ModelFile::load(dir.path / "foreign.safetensors"); });
  EXPECT_NE(notModel.find("format"), std::string::npos) << notModel;

  EXPECT_FALSE(errorOf([&] { ModelFile::load(dir.path / "missing.safetensors"); }).empty());
}

TEST(ModelFile, WrongWeightCountIsRefusedOnSave) {
  TempDir dir;
  ModelFile m = smallModel();
  m.weights.pop_back();
  EXPECT_THROW(m.save(dir.path / "x.safetensors"), clps::Error);
  EXPECT_FALSE(fs::exists(dir.path / "x.safetensors"));
}
