#include "clps/nn/model_config.hpp"

#include <cmath>
#include <random>
#include <sstream>

#include "clps/runtime/error.hpp"

namespace clps::nn {

const char* layerKindName(LayerKind k) {
  switch (k) {
    case LayerKind::PhotometricConv: return "photometric_conv";
    case LayerKind::SpatialConv: return "spatial_conv";
    case LayerKind::Conv3x3: return "conv3x3";
    case LayerKind::TransposedConv3x3: return "transposed_conv3x3";
    case LayerKind::Conv1x1: return "conv1x1";
  }
  return "?";
}

double LayerSpec::macsPerSample() const {
  const double taps = static_cast<double>(kernel) * kernel * cin * cout;
  switch (kind) {
    case LayerKind::PhotometricConv:  // over the w x w map at every spatial position
      return taps * outSize * outSize * spatialIn * spatialIn;
    case LayerKind::SpatialConv: {
      const double so = spatialIn - 2;
      return taps * outSize * outSize * so * so;
    }
    case LayerKind::TransposedConv3x3:  // every input pixel scatters 9 taps
      return taps * (outSize / 2.0) * (outSize / 2.0);
    default:
      return taps * outSize * outSize;
  }
}

namespace {
// Bounds far beyond any useful network (the paper's: w 48, b 5, f 16, 539,296 parameters) that keep
// a crafted configuration (f = 2^28 in a model file) from allocating without limit.
constexpr int kMaxW = 512, kMaxB = 15, kMaxF = 1024, kMaxConvs = 16;
constexpr double kMaxParameters = 1 << 28;  // 1 GiB of float32 weights
std::vector<LayerSpec> layerTable(const ModelConfig& c);
}  // namespace

void ModelConfig::validate() const {
  auto fail = [](const std::string& what) { throw clps::Error("model configuration: " + what); };
  if (b < 3 || b % 2 == 0 || b > kMaxB)
    fail("b (spatial patch size) must be odd, 3 to " + std::to_string(kMaxB) + ", got " + std::to_string(b));
  if (f < 1 || f > kMaxF) fail("f must be 1 to " + std::to_string(kMaxF) + ", got " + std::to_string(f));
  if (levels < 1 || levels > 6) fail("levels (B) must be 1..6, got " + std::to_string(levels));
  if (convsPerLevel < 1 || convsPerLevel > kMaxConvs)
    fail("convs per level must be 1 to " + std::to_string(kMaxConvs) + ", got " + std::to_string(convsPerLevel));
  if (w < 4 || w > kMaxW || w % (1 << levels) != 0)
    fail("w must be a multiple of 2^B = " + std::to_string(1 << levels) + " up to " + std::to_string(kMaxW) + ", got " +
         std::to_string(w));
  double parameters = 0;
  for (const auto& l : layerTable(*this)) parameters += static_cast<double>(l.weightCount());
  if (parameters > kMaxParameters)
    fail(describe() + " has " + std::to_string(static_cast<long long>(parameters)) + " parameters, more than the " +
         std::to_string(static_cast<long long>(kMaxParameters)) + " allowed");
}

std::vector<LayerSpec> ModelConfig::layers() const {
  validate();
  return layerTable(*this);
}

namespace {
// The layers of a configuration whose fields are within the bounds above (no check here).
std::vector<LayerSpec> layerTable(const ModelConfig& config) {
  const int w = config.w, b = config.b, f = config.f, levels = config.levels, convsPerLevel = config.convsPerLevel;
  std::vector<LayerSpec> out;
  auto add = [&](std::string name, LayerKind kind, int cin, int cout, int kernel, int size, int spatialIn, bool relu) {
    LayerSpec s;
    s.name = std::move(name);
    s.kind = kind;
    s.cin = cin, s.cout = cout, s.kernel = kernel, s.outSize = size, s.spatialIn = spatialIn, s.relu = relu;
    s.weightOffset = out.empty() ? 0 : out.back().weightOffset + out.back().weightCount();
    out.push_back(std::move(s));
  };
  int spatial = b, channels = 1;
  for (int k = 1; spatial > 1; ++k, spatial -= 2) {
    add("conv" + std::to_string(k) + "_obs", LayerKind::PhotometricConv, channels, f, 3, w, spatial, false);
    add("conv" + std::to_string(k) + "_spatial", LayerKind::SpatialConv, f, f, 3, w, spatial, true);
    channels = f;
  }
  for (int l = 1; l < levels; ++l) {
    for (int c = 1; c <= convsPerLevel; ++c)
      add("enc" + std::to_string(l) + "_conv" + std::to_string(c), LayerKind::Conv3x3, c == 1 ? channels : f << l,
          f << l, 3, w >> l, 0, true);
    channels = f << l;
  }
  for (int c = 1; c <= convsPerLevel; ++c)
    add("bott_conv" + std::to_string(c), LayerKind::Conv3x3, c == 1 ? channels : f << levels, f << levels, 3,
        w >> levels, 0, true);
  channels = f << levels;
  for (int l = levels; l >= 1; --l) {
    const int outChannels = f << (l - 1), size = w >> (l - 1);
    add("dec" + std::to_string(l) + "_tconv", LayerKind::TransposedConv3x3, channels, outChannels, 3, size, 0, true);
    for (int c = 1; c <= convsPerLevel; ++c)
      add("dec" + std::to_string(l) + "_conv" + std::to_string(c), LayerKind::Conv3x3,
          c == 1 ? 2 * outChannels : outChannels, outChannels, 3, size, 0, true);
    channels = outChannels;
  }
  add("final_1x1", LayerKind::Conv1x1, f, 1, 1, w, 0, false);
  return out;
}
}  // namespace

size_t ModelConfig::parameterCount() const {
  const auto l = layers();
  return l.back().weightOffset + l.back().weightCount();
}

double ModelConfig::macsPerSample() const {
  double s = 0;
  for (const auto& l : layers()) s += l.macsPerSample();
  return s;
}

double ModelConfig::macs4dPerSample() const {
  double s = 0;
  for (const auto& l : layers())
    if (l.kind == LayerKind::PhotometricConv || l.kind == LayerKind::SpatialConv) s += l.macsPerSample();
  return s;
}

double ModelConfig::macsPerPixelFullyConvolutional() const {
  double s = 0;
  for (const auto& l : layers()) {
    const bool is4d = l.kind == LayerKind::PhotometricConv || l.kind == LayerKind::SpatialConv;
    s += is4d ? static_cast<double>(l.weightCount()) * l.outSize * l.outSize : l.macsPerSample();
  }
  return s;
}

nlohmann::json ModelConfig::toJson() const {
  return {{"w", w}, {"b", b}, {"f", f}, {"levels", levels}, {"convs_per_level", convsPerLevel}};
}

ModelConfig ModelConfig::fromJson(const nlohmann::json& j) {
  ModelConfig c;
  try {
    c.w = j.at("w").get<int>();
    c.b = j.at("b").get<int>();
    c.f = j.at("f").get<int>();
    c.levels = j.at("levels").get<int>();
    c.convsPerLevel = j.at("convs_per_level").get<int>();
  } catch (const nlohmann::json::exception& e) {
    throw clps::Error(std::string("model configuration: ") + e.what());
  }
  c.validate();
  return c;
}

bool ModelConfig::operator==(const ModelConfig& o) const {
  return w == o.w && b == o.b && f == o.f && levels == o.levels && convsPerLevel == o.convsPerLevel;
}

std::string ModelConfig::describe() const {
  std::ostringstream s;
  s << "w=" << w << " b=" << b << " f=" << f << " B=" << levels << " convs=" << convsPerLevel;
  return s.str();
}

std::vector<float> glorotUniformInit(const ModelConfig& config, unsigned long long seed) {
  std::mt19937_64 rng(seed);
  std::vector<float> weights(config.parameterCount());
  for (const auto& l : config.layers()) {
    const double rf = static_cast<double>(l.kernel) * l.kernel;
    const double limit = std::sqrt(6.0 / (rf * l.cin + rf * l.cout));
    std::uniform_real_distribution<double> u(-limit, limit);
    for (size_t i = 0; i < l.weightCount(); ++i) weights[l.weightOffset + i] = static_cast<float>(u(rng));
  }
  return weights;
}

}  // namespace clps::nn
