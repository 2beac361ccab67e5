// The --decoder option of the tools that decode heat-maps (clps-infer, clps-eval, clps-train
// --evaluate): one definition, so that its values, default and error are the same everywhere.
#pragma once

#include <CLI/CLI.hpp>

#include <string>

#include "clps/nn/heatmap.hpp"
#include "clps/runtime/error.hpp"

namespace clps::cli {

// Sets `decoding` from --decoder NAME (com or log-parabola); it starts at the inference default.
// A bad name is a usage error, reported before any work (CLI11's validation exit status).
inline CLI::Option* addDecoderOption(CLI::App& app, nn::HeatmapDecoding& decoding, const std::string& help) {
  decoding = nn::kDefaultInferenceDecoding;
  return app
      .add_option_function<std::string>(
          "--decoder", [&decoding](const std::string& name) { decoding = nn::parseDecoding(name); }, help)
      ->check([](const std::string& name) {
        try {
          nn::parseDecoding(name);
          return std::string();
        } catch (const clps::Error& e) {
          return std::string(e.what());
        }
      })
      ->default_str(nn::decodingName(nn::kDefaultInferenceDecoding));
}

}  // namespace clps::cli
