// The network of docs/method.md (Honzatko et al. 2021) as a configuration and a table of layers.
// Defaults are the paper's: w = 48, b = 5, f = 16, B = 3 poolings, two convolutions per level,
// 539,296 parameters, about 189 M multiply-accumulates per sample.
//
// Layer order and names (the golden fixture and the weights file use them):
//   conv{k}_obs, conv{k}_spatial          k = 1 .. (b-1)/2: the separable 4D part (b -> 1), a
//                                         photometric then a spatial convolution ("obs": the
//                                         file format's and the PyTorch peer's name for the
//                                         photometric one; the code calls it photometric)
//   enc{l}_conv{c}                        l = 1 .. B-1: maxpool, then convsPerLevel 3x3 convs, f*2^l
//   bott_conv{c}                          maxpool, convsPerLevel 3x3 convs, f*2^B at w/2^B
//   dec{l}_tconv, dec{l}_conv{c}          l = B .. 1: 3x3 stride-2 transposed conv to f*2^(l-1),
//                                         concatenated with skip l, convsPerLevel 3x3 convs
//   final_1x1                             f -> 1, no ReLU: the heat-map
// Every layer but final_1x1 is followed by a ReLU, except the photometric convolutions.
#pragma once

#include <cstddef>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace clps::nn {

enum class LayerKind { PhotometricConv, SpatialConv, Conv3x3, TransposedConv3x3, Conv1x1 };
const char* layerKindName(LayerKind k);

struct LayerSpec {
  std::string name;
  LayerKind kind;
  int cin = 0, cout = 0;
  int kernel = 3;          // kh = kw
  int outSize = 0;         // U-Net layers: output height = width; 4D layers: w
  int spatialIn = 0;       // 4D layers: spatial extent in (b, then b-2, ...); 0 otherwise
  bool relu = true;        // ReLU after this layer
  size_t weightOffset = 0; // in floats, into the one flat parameter buffer
  size_t weightCount() const { return static_cast<size_t>(kernel) * kernel * cin * cout; }
  std::vector<int> weightShape() const { return {kernel, kernel, cin, cout}; }  // [kh][kw][Cin][Cout]
  double macsPerSample() const;
};

struct ModelConfig {
  int w = 48;              // observation-map size
  int b = 5;               // spatial patch size (odd; (b-1)/2 photometric+spatial pairs reduce it to 1)
  int f = 16;              // base channel count
  int levels = 3;          // B: number of 2x2 poolings
  int convsPerLevel = 2;   // 3x3 convolutions per U-Net level

  // Throws clps::Error naming the offending field when the configuration is impossible.
  void validate() const;
  std::vector<LayerSpec> layers() const;  // in forward order, with offsets into the flat buffer
  size_t parameterCount() const;
  double macsPerSample() const;            // per sample evaluated alone
  double macs4dPerSample() const;          // the separable 4D part only
  // Per pixel evaluated fully-convolutionally: each 4D layer once per position of the pixel grid
  // (neighbours share it; a tile's halo not counted) plus one U-Net evaluation.
  double macsPerPixelFullyConvolutional() const;

  nlohmann::json toJson() const;
  static ModelConfig fromJson(const nlohmann::json& j);  // throws clps::Error on missing/bad fields
  bool operator==(const ModelConfig& o) const;
  std::string describe() const;  // "w=48 b=5 f=16 B=3 convs=2"
};

// Keras' Glorot-uniform initialisation of every layer, U(-l, l), l = sqrt(6 / (fan_in + fan_out)),
// fan_in = kh*kw*Cin, fan_out = kh*kw*Cout, from a seeded generator. Returns the flat buffer.
std::vector<float> glorotUniformInit(const ModelConfig& config, unsigned long long seed);

}  // namespace clps::nn
