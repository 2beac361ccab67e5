// The layer table of the network: the paper's parameter and operation counts, names, validation.
#include <gtest/gtest.h>

#include <cmath>

#include "clps/nn/model_config.hpp"
#include "clps/runtime/error.hpp"

using namespace clps::nn;

TEST(ModelConfig, DefaultsMatchThePaper) {
  ModelConfig c;
  EXPECT_EQ(c.parameterCount(), 539296u);  // docs/method.md
  EXPECT_NEAR(c.macsPerSample() / 1e6, 189, 1);
  EXPECT_NEAR(c.macs4dPerSample() / 1e6, 109, 0.5);
  const auto layers = c.layers();
  ASSERT_EQ(layers.size(), 4u + 4u + 2u + 9u + 1u);
  EXPECT_EQ(layers.front().name, "conv1_obs");
  EXPECT_EQ(layers.front().cin, 1);
  EXPECT_EQ(layers[3].name, "conv2_spatial");
  EXPECT_EQ(layers[4].name, "enc1_conv1");
  EXPECT_EQ(layers[8].name, "bott_conv1");
  EXPECT_EQ(layers[8].cout, 128);
  EXPECT_EQ(layers[8].outSize, 6);
  EXPECT_EQ(layers[10].name, "dec3_tconv");
  EXPECT_EQ(layers[10].outSize, 12);
  EXPECT_EQ(layers[11].cin, 128);  // concatenated 64 + 64
  EXPECT_EQ(layers.back().name, "final_1x1");
  EXPECT_FALSE(layers.back().relu);
  EXPECT_FALSE(layers.front().relu);  // no ReLU between a photometric conv and its spatial conv
}

TEST(ModelConfig, OffsetsTileTheFlatBuffer) {
  ModelConfig c;
  size_t next = 0;
  for (const auto& l : c.layers()) {
    EXPECT_EQ(l.weightOffset, next) << l.name;
    next += l.weightCount();
  }
  EXPECT_EQ(next, c.parameterCount());
}

TEST(ModelConfig, InvalidConfigurationsAreRejectedByName) {
  ModelConfig c;
  c.w = 44;  // not a multiple of 8
  try {
    c.validate();
    FAIL();
  } catch (const clps::Error& e) {
    EXPECT_NE(std::string(e.what()).find("w must be"), std::string::npos);
  }
  c = ModelConfig{};
  c.b = 4;
  EXPECT_THROW(c.validate(), clps::Error);
  EXPECT_THROW(ModelConfig::fromJson({{"w", 48}}), clps::Error);
}

TEST(ModelConfig, JsonRoundTrip) {
  ModelConfig c;
  c.w = 32, c.f = 8;
  EXPECT_EQ(ModelConfig::fromJson(c.toJson()), c);
}

TEST(ModelConfig, GlorotUniformBoundsAndSpread) {
  ModelConfig c;
  const auto wts = glorotUniformInit(c, 7);
  for (const auto& l : c.layers()) {
    const double limit = std::sqrt(6.0 / (l.kernel * l.kernel * (l.cin + l.cout)));
    double maxAbs = 0, sumSq = 0;
    for (size_t i = 0; i < l.weightCount(); ++i) {
      maxAbs = std::max(maxAbs, std::abs(double(wts[l.weightOffset + i])));
      sumSq += double(wts[l.weightOffset + i]) * wts[l.weightOffset + i];
    }
    EXPECT_LE(maxAbs, limit) << l.name;
    if (l.weightCount() > 1000) {  // variance of U(-l, l) is l^2 / 3
      EXPECT_NEAR(sumSq / l.weightCount(), limit * limit / 3, 0.1 * limit * limit / 3) << l.name;
    }
  }
  EXPECT_EQ(wts, glorotUniformInit(c, 7));
  EXPECT_NE(wts, glorotUniformInit(c, 8));
}

// A crafted configuration (f = 2^28 in a model file) ended in std::vector's
// length error; every field is bounded, and so is the parameter count, each named.
TEST(ModelConfig, AbsurdValuesAreRejectedNamingTheBound) {
  auto expectError = [](ModelConfig c, const std::string& expect) {
    try {
      c.validate();
      ADD_FAILURE() << "accepted; expected " << expect;
    } catch (const clps::Error& e) {
      EXPECT_NE(std::string(e.what()).find(expect), std::string::npos) << e.what();
    }
  };
  ModelConfig c;
  c.f = 1 << 28;
  expectError(c, "f must be 1 to 1024, got 268435456");
  c = ModelConfig{};
  c.w = 1 << 20;
  expectError(c, "up to 512");
  c = ModelConfig{};
  c.b = 101;
  expectError(c, "b (spatial patch size) must be odd, 3 to 15");
  c = ModelConfig{};
  c.convsPerLevel = 1000;
  expectError(c, "convs per level must be 1 to 16");
  c = ModelConfig{};
  c.f = 1024, c.levels = 6, c.w = 512;
  expectError(c, "parameters, more than the 268435456 allowed");
  EXPECT_THROW(ModelConfig::fromJson({{"w", 48}, {"b", 5}, {"f", 1 << 28}, {"levels", 3}, {"convs_per_level", 2}}), clps::Error);
}
