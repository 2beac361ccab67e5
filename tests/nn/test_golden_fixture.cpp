// The golden PyTorch fixture (tests/fixtures/golden_unet4d_small.safetensors, written by
// tools/golden/make_golden_fixture.py) is internally consistent with clps' references and
// layouts: the configuration and layer table match ModelConfig; the C++ references of the heat-map
// loss, RMSprop, max-pool, concatenation and ReLU reproduce the recorded loss, gradients, updates
// and activations; small inline convolutions confirm the fixture's conv, 4D and transposed-conv
// semantics (docs/kernels.md). Host-only: no OpenCL.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <nlohmann/json.hpp>

#include "clps/nn/activation.hpp"
#include "clps/nn/concat.hpp"
#include "clps/nn/heatmap.hpp"
#include "clps/nn/layer_tensors.hpp"
#include "clps/nn/maxpool.hpp"
#include "clps/nn/model_config.hpp"
#include "clps/nn/rmsprop.hpp"
#include "clps/nn/safetensors.hpp"
#include "support/harness.hpp"

using namespace clps;
using namespace clps::nn;
using clps::testing::compareNear;
using clps::testing::kBackwardTol;
using clps::testing::kForwardTol;

namespace {

const std::filesystem::path kFixture = std::filesystem::path(CLPS_SOURCE_DIR) / "tests/fixtures/golden_unet4d_small.safetensors";

class GoldenFixture : public ::testing::Test {
 protected:
  static void SetUpTestSuite() { file_ = new SafetensorsFile(SafetensorsFile::read(kFixture)); }
  static void TearDownTestSuite() {
    delete file_;
    file_ = nullptr;
  }
  static const SafetensorsFile& f() { return *file_; }
  static ModelConfig config() { return ModelConfig::fromJson(nlohmann::json::parse(f().metadata("config"))); }
  static int batch() { return std::stoi(f().metadata("batch")); }
  static std::vector<double> d(const std::string& name) { return f().doubles(name); }
  static std::vector<float> fl(const std::string& name) { return f().floats(name); }
  static ImageShape imageShape(const std::string& name) {
    const auto& s = f().info(name).shape;
    EXPECT_EQ(s.size(), 4u) << name;
    return {int(s[0]), int(s[1]), int(s[2]), int(s[3])};
  }

 private:
  static SafetensorsFile* file_;
};
SafetensorsFile* GoldenFixture::file_ = nullptr;

// 3x3 'same' (pad 1) or 1x1 convolution, NHWC x HWIO, in double.
std::vector<double> conv2dSame(const std::vector<double>& x, const ImageShape& s, const std::vector<double>& w, int k,
                               int cout) {
  std::vector<double> y(s.pixels() * cout, 0.0);
  const int pad = k / 2;
  for (int n = 0; n < s.n; ++n)
    for (int oy = 0; oy < s.h; ++oy)
      for (int ox = 0; ox < s.w; ++ox)
        for (int ky = 0; ky < k; ++ky)
          for (int kx = 0; kx < k; ++kx) {
            const int iy = oy + ky - pad, ix = ox + kx - pad;
            if (iy < 0 || iy >= s.h || ix < 0 || ix >= s.w) continue;
            for (int ci = 0; ci < s.c; ++ci) {
              const double v = x[s.at(n, iy, ix, ci)];
              for (int co = 0; co < cout; ++co)
                y[((size_t(n) * s.h + oy) * s.w + ox) * cout + co] += v * w[((size_t(ky) * k + kx) * s.c + ci) * cout + co];
            }
          }
  return y;
}

// The binding transposed convolution of docs/kernels.md: out[2iy+ky][2ix+kx] += in[iy][ix] W[ky][kx].
std::vector<double> tconvKerasSame(const std::vector<double>& x, const ImageShape& s, const std::vector<double>& w,
                                   int cout) {
  const int oh = 2 * s.h, ow = 2 * s.w;
  std::vector<double> y(size_t(s.n) * oh * ow * cout, 0.0);
  for (int n = 0; n < s.n; ++n)
    for (int iy = 0; iy < s.h; ++iy)
      for (int ix = 0; ix < s.w; ++ix)
        for (int ky = 0; ky < 3; ++ky)
          for (int kx = 0; kx < 3; ++kx) {
            const int oy = 2 * iy + ky, ox = 2 * ix + kx;
            if (oy >= oh || ox >= ow) continue;
            for (int ci = 0; ci < s.c; ++ci)
              for (int co = 0; co < cout; ++co)
                y[((size_t(n) * oh + oy) * ow + ox) * cout + co] +=
                    x[s.at(n, iy, ix, ci)] * w[((size_t(ky) * 3 + kx) * s.c + ci) * cout + co];
          }
  return y;
}

}  // namespace

TEST_F(GoldenFixture, ConfigurationAndLayerTableMatchModelConfig) {
  const ModelConfig c = config();
  EXPECT_EQ(c.w, 8);
  EXPECT_EQ(c.b, 5);
  EXPECT_EQ(c.f, 4);
  EXPECT_EQ(c.levels, 3);
  EXPECT_EQ(c.convsPerLevel, 2);
  EXPECT_EQ(batch(), 3);
  size_t total = 0;
  for (const auto& layer : c.layers()) {
    SCOPED_TRACE(layer.name);
    const auto shape = layer.weightShape();
    const std::vector<int64_t> want(shape.begin(), shape.end());
    EXPECT_EQ(f().info("weights/" + layer.name).shape, want);
    for (int s = 0; s < 3; ++s) {
      EXPECT_EQ(f().info("step" + std::to_string(s) + "/grad/" + layer.name).shape, want);
      EXPECT_EQ(f().info("step" + std::to_string(s) + "/weights_after/" + layer.name).shape, want);
    }
    total += layer.weightCount();
  }
  EXPECT_EQ(total, c.parameterCount());
  const std::vector<int64_t> inputShape = {3, 5, 5, 8, 8, 1};
  EXPECT_EQ(f().info("input").shape, inputShape);
  EXPECT_EQ(f().info("normals").shape, (std::vector<int64_t>{3, 3}));
  EXPECT_EQ(f().info("step2/output").shape, (std::vector<int64_t>{3, 8, 8}));
}

TEST_F(GoldenFixture, InputsAreValid) {
  const auto x = fl("input");
  const size_t zeros = std::count(x.begin(), x.end(), 0.0f);
  EXPECT_TRUE(std::all_of(x.begin(), x.end(), [](float v) { return v >= 0; }));
  EXPECT_GT(zeros, x.size() / 5);  // sparse like real observation maps
  EXPECT_LT(zeros, x.size() * 3 / 5);
  const auto n = d("normals");
  for (int k = 0; k < 3; ++k) {
    EXPECT_NEAR(n[3 * k] * n[3 * k] + n[3 * k + 1] * n[3 * k + 1] + n[3 * k + 2] * n[3 * k + 2], 1.0, 1e-6);
    EXPECT_GT(n[3 * k + 2], 0.0);
  }
}

TEST_F(GoldenFixture, HeatmapLossTargetAndOutputGradientMatchTheReference) {
  const int w = config().w, n = batch();
  EXPECT_TRUE(compareNear("target", fl("target"), ref::heatmapTarget(d("normals"), n, w), kForwardTol));
  double previous = 1e300;
  for (int s = 0; s < 3; ++s) {
    SCOPED_TRACE("step " + std::to_string(s));
    const std::string p = "step" + std::to_string(s) + "/";
    std::vector<double> grad;
    const double loss = ref::heatmapLoss(d(p + "output"), d("normals"), n, w, &grad);
    EXPECT_TRUE(compareNear("loss", fl(p + "loss"), std::vector<double>{loss}, kForwardTol));
    EXPECT_TRUE(compareNear("d loss / d output", fl(p + "grad_output"), grad, kBackwardTol));
    EXPECT_LT(loss, previous);  // training lowers the loss on this batch
    previous = loss;
  }
}

TEST_F(GoldenFixture, KerasRmsPropReproducesEveryUpdate) {
  const double lr = std::stod(f().metadata("learning_rate"));
  EXPECT_EQ(lr, 1e-3);
  for (const auto& layer : config().layers()) {
    SCOPED_TRACE(layer.name);
    auto weights = d("weights/" + layer.name);
    std::vector<double> ms(weights.size(), 0.0);
    for (int s = 0; s < 3; ++s) {
      const std::string p = "step" + std::to_string(s) + "/";
      ref::rmsPropStep(weights, d(p + "grad/" + layer.name), ms, lr);
      EXPECT_TRUE(compareNear(p + "weights_after", fl(p + "weights_after/" + layer.name), weights, kForwardTol));
      weights = d(p + "weights_after/" + layer.name);  // the stored (float32) state continues
    }
  }
}

TEST_F(GoldenFixture, MaxPoolConcatAndReluReproduceTheRecordedActivations) {
  const ModelConfig c = config();
  const int n = batch(), w = c.w, f0 = c.f;
  const std::string a = "step0/act/";
  // Skip 1: the last spatial conv's output [N][1][1][w][w][f] is the U-Net's [N][w][w][f].
  const std::string lastSpatial = a + "conv" + std::to_string((c.b - 1) / 2) + "_spatial";
  const ImageShape skip1{n, w, w, f0};
  ASSERT_EQ(f().info(lastSpatial).elementCount(), skip1.count());
  const std::vector<std::pair<std::string, ImageShape>> pools = {
      {a + "enc1_pool", skip1}, {a + "enc2_pool", imageShape(a + "enc1_conv2")}, {a + "bott_pool", imageShape(a + "enc2_conv2")}};
  const std::vector<std::string> poolInputs = {lastSpatial, a + "enc1_conv2", a + "enc2_conv2"};
  for (size_t i = 0; i < pools.size(); ++i)
    EXPECT_TRUE(compareNear(pools[i].first, fl(pools[i].first), ref::maxPool2x2Forward(d(poolInputs[i]), pools[i].second),
                            kForwardTol));
  const std::vector<std::pair<int, std::string>> skips = {{3, a + "enc2_conv2"}, {2, a + "enc1_conv2"}, {1, lastSpatial}};
  for (const auto& [level, skip] : skips) {
    const std::string up = a + "dec" + std::to_string(level) + "_tconv";
    const ImageShape us = imageShape(up);
    const int cb = static_cast<int>(f().info(skip).elementCount() / us.pixels());
    EXPECT_TRUE(compareNear(up + " ++ skip", fl(a + "dec" + std::to_string(level) + "_concat"),
                            ref::concatChannels(d(up), d(skip), us, cb), kForwardTol));
  }
  // Every activation after a ReLU is its own ReLU, and has zeros; the photometric convs (no ReLU) and the
  // final 1x1 have negative values.
  for (const auto& name : f().names()) {
    if (name.rfind(a, 0) != 0) continue;
    const auto v = d(name);
    const bool hasNegative = std::any_of(v.begin(), v.end(), [](double x) { return x < 0; });
    const bool noRelu = name.find("_obs") != std::string::npos || name.find("final_1x1") != std::string::npos;
    if (noRelu) {
      EXPECT_TRUE(hasNegative) << name;
    } else {
      EXPECT_TRUE(compareNear(name + " = relu(" + name + ")", fl(name), ref::reluForward(v), kForwardTol));
      EXPECT_TRUE(std::count(v.begin(), v.end(), 0.0) > 0) << name << " has no zero: was a ReLU applied?";
    }
  }
  EXPECT_TRUE(compareNear("final_1x1 = output", fl(a + "final_1x1"), d("step0/output"), kForwardTol));
}

// The fixture's convolutions follow docs/kernels.md: 'same' 3x3 convs in NHWC x HWIO, the 1x1
// head, the Keras 'same' transposed conv (oy = 2 iy + ky), and the separable 4D part.
TEST_F(GoldenFixture, ConvolutionSemanticsMatchDocsKernels) {
  const ModelConfig c = config();
  const int n = batch(), w = c.w;
  const std::string a = "step0/act/";
  // enc1_conv1: relu(conv3x3(enc1_pool)).
  {
    const ImageShape s = imageShape(a + "enc1_pool");
    const auto y = ref::reluForward(conv2dSame(d(a + "enc1_pool"), s, d("weights/enc1_conv1"), 3, 2 * c.f));
    EXPECT_TRUE(compareNear("enc1_conv1", fl(a + "enc1_conv1"), y, kForwardTol));
  }
  // dec2_tconv: relu(tconv(dec3_conv2)).
  {
    const ImageShape s = imageShape(a + "dec3_conv2");
    const auto y = ref::reluForward(tconvKerasSame(d(a + "dec3_conv2"), s, d("weights/dec2_tconv"), 2 * c.f));
    EXPECT_TRUE(compareNear("dec2_tconv", fl(a + "dec2_tconv"), y, kForwardTol));
  }
  // final_1x1 (no ReLU).
  {
    const ImageShape s = imageShape(a + "dec1_conv2");
    const auto y = conv2dSame(d(a + "dec1_conv2"), s, d("weights/final_1x1"), 1, 1);
    EXPECT_TRUE(compareNear("final_1x1", fl("step0/output"), y, kForwardTol));
  }
  // conv1_obs: 3x3 'same' over (v, u) at each of the b x b positions, 1 -> f.
  {
    const ImageShape s{n * c.b * c.b, w, w, 1};
    const auto y = conv2dSame(d("input"), s, d("weights/conv1_obs"), 3, c.f);
    EXPECT_TRUE(compareNear("conv1_obs", fl(a + "conv1_obs"), y, kForwardTol));
  }
  // conv1_spatial: 3x3 'valid' over the two spatial axes, shared over the w x w cells, + ReLU.
  {
    const auto x = d(a + "conv1_obs"), wt = d("weights/conv1_spatial");
    const int b = c.b, ob = b - 2, ch = c.f;
    std::vector<double> y(size_t(n) * ob * ob * w * w * ch, 0.0);
    auto at = [&](int s, int i, int j, int v, int u, int k, int extent) {
      return ((((size_t(s) * extent + i) * extent + j) * w + v) * w + u) * ch + k;
    };
    for (int s = 0; s < n; ++s)
      for (int i = 0; i < ob; ++i)
        for (int j = 0; j < ob; ++j)
          for (int v = 0; v < w; ++v)
            for (int u = 0; u < w; ++u)
              for (int ki = 0; ki < 3; ++ki)
                for (int kj = 0; kj < 3; ++kj)
                  for (int ci = 0; ci < ch; ++ci)
                    for (int co = 0; co < ch; ++co)
                      y[at(s, i, j, v, u, co, ob)] +=
                          x[at(s, i + ki, j + kj, v, u, ci, b)] * wt[((size_t(ki) * 3 + kj) * ch + ci) * ch + co];
    EXPECT_TRUE(compareNear("conv1_spatial", fl(a + "conv1_spatial"), ref::reluForward(y), kForwardTol));
  }
}

// The flat-buffer view of the per-layer tensors (what the OpenCL model uses) round-trips.
TEST_F(GoldenFixture, LayerTensorsMapToTheFlatParameterBuffer) {
  const ModelConfig c = config();
  const auto flat = readLayerTensors(f(), c, "weights/");
  ASSERT_EQ(flat.size(), c.parameterCount());
  const auto layers = c.layers();
  const auto& dec2 = *std::find_if(layers.begin(), layers.end(), [](const LayerSpec& l) { return l.name == "dec2_tconv"; });
  const auto direct = fl("weights/dec2_tconv");
  EXPECT_TRUE(std::equal(direct.begin(), direct.end(), flat.begin() + static_cast<std::ptrdiff_t>(dec2.weightOffset)));
  SafetensorsWriter w;
  addLayerTensors(w, c, "grad/", readLayerTensors(f(), c, "step1/grad/"));
  const auto back = SafetensorsFile::parse(w.serialize(), "memory");
  EXPECT_EQ(readLayerTensors(back, c, "grad/"), readLayerTensors(f(), c, "step1/grad/"));
  EXPECT_THROW(readLayerTensors(f(), c, "no_such_prefix/"), clps::Error);
  ModelConfig other = c;
  other.f = 8;
  EXPECT_THROW(readLayerTensors(f(), other, "weights/"), clps::Error);  // shapes differ
  EXPECT_THROW(addLayerTensors(w, other, "x/", flat), clps::Error);
}
