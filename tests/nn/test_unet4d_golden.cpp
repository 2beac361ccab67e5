// The whole OpenCL network against the PyTorch golden fixture (tools/golden/make_golden_fixture.py,
// w = 8, b = 5, f = 4, B = 3, batch 3): every activation of the first forward pass, the heat-map
// output and the loss of each of three steps, every weight gradient, and the weights after each
// Keras-RMSprop update. The steps chain on our own updated weights, as training does.
// CLPS_TEST_LABEL_DEVICE
#include <nlohmann/json.hpp>

#include "clps/nn/heatmap.hpp"
#include "clps/nn/rmsprop.hpp"
#include "clps/nn/safetensors.hpp"
#include "clps/nn/unet4d.hpp"
#include "support/harness.hpp"

using namespace clps;
using clps::testing::compareNear;
using clps::testing::kBackwardTol;
using clps::testing::kForwardTol;

namespace {

const char* kFixture = CLPS_SOURCE_DIR "/tests/fixtures/golden_unet4d_small.safetensors";

std::vector<float> denseWeights(const nn::SafetensorsFile& f, const nn::ModelConfig& config, const std::string& prefix) {
  std::vector<float> dense(config.parameterCount());
  for (const auto& l : config.layers()) {
    const auto w = f.floats(prefix + l.name, {l.kernel, l.kernel, l.cin, l.cout});
    std::copy(w.begin(), w.end(), dense.begin() + l.weightOffset);
  }
  return dense;
}

std::vector<float> layerSlice(const std::vector<float>& dense, const nn::LayerSpec& l) {
  return {dense.begin() + l.weightOffset, dense.begin() + l.weightOffset + l.weightCount()};
}

}  // namespace

TEST(UNet4dGolden, ReproducesThePyTorchReferenceForThreeSteps) {
  auto& ctx = clps::testing::testContext();
  const auto fixture = nn::SafetensorsFile::read(kFixture);
  const auto config = nn::ModelConfig::fromJson(nlohmann::json::parse(fixture.metadata("config")));
  const int batch = std::stoi(fixture.metadata("batch"));
  const float lr = std::stof(fixture.metadata("learning_rate"));
  ASSERT_EQ(config.w, 8);

  nn::UNet4d net(ctx, config, batch);
  net.setWeights(denseWeights(fixture, config, "weights/"));
  cl::Buffer input(ctx, net.inputCount() * sizeof(float));
  input.write(fixture.floats("input"));
  cl::Buffer normals(ctx, batch * 3 * sizeof(float));
  normals.write(fixture.floats("normals"));
  cl::Buffer gradHeatmap(ctx, net.heatmapCount() * sizeof(float));
  nn::HeatmapLoss loss(ctx, batch, config.w);
  nn::RmsProp optimiser(ctx, net.deviceParameterCount());

  for (int step = 0; step < 3; ++step) {
    SCOPED_TRACE("step " + std::to_string(step));
    const std::string s = "step" + std::to_string(step) + "/";
    net.forward(input);
    if (step == 0) {  // layer by layer, so a failure points at the first layer that disagrees
      for (const auto& l : config.layers()) {
        // The pairs run as one op each (FusedConv4d, CombinedConv4d): their conv{k}_obs outputs never exist.
        if (l.name == "conv1_obs" || l.name == "conv2_obs") {
          EXPECT_THROW(net.activation(l.name), clps::Error);
          continue;
        }
        const auto expected = fixture.floats("step0/act/" + l.name);
        EXPECT_TRUE(compareNear(l.name + " activation", net.activation(l.name).read<float>(expected.size()), expected,
                                kForwardTol));
      }
    }
    const auto expectedOut = fixture.floats(s + "output");
    ASSERT_TRUE(compareNear("heat-map", net.heatmap().read<float>(expectedOut.size()), expectedOut, kForwardTol));

    loss.forwardBackward(net.heatmap(), normals, gradHeatmap);
    const double expectedLoss = fixture.floats(s + "loss").at(0);
    EXPECT_NEAR(loss.readLoss(), expectedLoss, 1e-5 + 1e-4 * std::abs(expectedLoss));
    const auto expectedGradOut = fixture.floats(s + "grad_output");
    EXPECT_TRUE(compareNear("d loss / d heat-map", gradHeatmap.read<float>(expectedGradOut.size()), expectedGradOut,
                            kForwardTol));

    net.backward(gradHeatmap);
    const auto grads = net.gradients();
    for (const auto& l : config.layers()) {
      const auto expected = fixture.floats(s + "grad/" + l.name);
      EXPECT_TRUE(compareNear(l.name + " gradient", layerSlice(grads, l), expected, kBackwardTol));
    }

    optimiser.step(net.deviceWeights(), net.deviceGradients(), lr);
    const auto after = net.weights();
    const auto expectedAfter = denseWeights(fixture, config, s + "weights_after/");
    for (const auto& l : config.layers())
      EXPECT_TRUE(compareNear(l.name + " weights after the update", layerSlice(after, l), layerSlice(expectedAfter, l),
                              kBackwardTol));
  }
}

// Inference on patches (Mode::Inference) runs the first 4D pair fused and keeps no gradient
// buffers: its heat-map equals the PyTorch forward as the training network's does.
TEST(UNet4dGolden, InferenceModeForwardMatchesThePyTorchReference) {
  auto& ctx = clps::testing::testContext();
  const auto fixture = nn::SafetensorsFile::read(kFixture);
  const auto config = nn::ModelConfig::fromJson(nlohmann::json::parse(fixture.metadata("config")));
  const int batch = std::stoi(fixture.metadata("batch"));
  nn::UNet4d net(ctx, config, batch, nn::UNet4d::Mode::Inference);
  net.setWeights(denseWeights(fixture, config, "weights/"));
  cl::Buffer input(ctx, net.inputCount() * sizeof(float));
  input.write(fixture.floats("input"));
  net.forward(input);
  const auto expected = fixture.floats("step0/output");
  EXPECT_TRUE(compareNear("heat-map", net.heatmap().read<float>(expected.size()), expected, kForwardTol));
  const auto expectedSpatial = fixture.floats("step0/act/conv1_spatial");
  EXPECT_TRUE(compareNear("conv1_spatial activation", net.activation("conv1_spatial").read<float>(expectedSpatial.size()),
                          expectedSpatial, kForwardTol));
  EXPECT_THROW(net.activation("conv1_obs"), clps::Error);
}
