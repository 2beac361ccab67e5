// The --light-subset and --requantise options of clps-infer and clps-eval
// (clps/ps/light_subset.hpp, clps/ps/requantisation.hpp): one definition, so that both tools
// accept, report and record a protocol the same way. The values are parsed in the tool's body
// (ps::parseLightSubset, ps::parseRequantisation), so a bad one exits with status 2 before any
// work, like every other bad input.
#pragma once

#include <CLI/CLI.hpp>

#include <iostream>
#include <nlohmann/json.hpp>
#include <string>

#include "clps/ps/light_subset.hpp"
#include "clps/ps/requantisation.hpp"

namespace clps::cli {

inline CLI::Option* addLightSubsetOption(CLI::App& app, std::string& spec) {
  return app
      .add_option("--light-subset", spec,
                  "use only these lights, after any dropped images: even:N (N spread evenly over the directions), "
                  "first:N, or image numbers 1,5,9 (1-based, the folder's numbering)")
      ->capture_default_str();
}

// One line on stderr naming the images in use (nothing for all of them).
inline void reportLightSubset(const ps::LightSubset& s, const ps::PhotometricData& d) {
  if (s.kind == ps::LightSubset::Kind::All) return;
  std::cerr << d.name << ": light subset " << s.spec << ": images";
  for (size_t i = 0; i < d.imageNumbers.size(); ++i) std::cerr << (i ? ", " : " ") << d.imageNumbers[i];
  std::cerr << "\n";
}

// The subset as stats.json and eval.json record it: its spec and the images used (1-based).
inline void describeLightSubset(const ps::LightSubset& s, const ps::PhotometricData& d, nlohmann::json& j) {
  j["light_subset"] = s.spec;
  j["image_numbers"] = d.imageNumbers;
}

inline CLI::Option* addRequantiseOption(CLI::App& app, std::string& spec) {
  return app
      .add_option("--requantise", spec,
                  "simulate an export of the images: BITS (8 or 16) or BITS:EXPOSURE, each channel value v "
                  "becoming round(min(1, v x EXPOSURE) x (2^BITS - 1)) / (2^BITS - 1) while loading (e.g. 8: "
                  "a 16-bit object's 8-bit export; 8:0.3 a darker one; docs/inputs.md)")
      ->capture_default_str();
}

// One line on stderr saying the images were re-quantised (nothing when they were not).
inline void reportRequantisation(const ps::Requantisation& r, const ps::PhotometricData& d) {
  if (!r.active()) return;
  std::cerr << d.name << ": images re-quantised to " << r.bits << " bits at exposure " << r.exposure << "\n";
}

// As stats.json and eval.json record it: the spec, or "none".
inline void describeRequantisation(const ps::Requantisation& r, nlohmann::json& j) { j["requantise"] = r.spec; }

}  // namespace clps::cli
