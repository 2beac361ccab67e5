// The --light-subset option of clps-infer and clps-eval (clps/ps/light_subset.hpp): one
// definition, so that both tools accept, report and record a subset the same way. The value is
// parsed in the tool's body (ps::parseLightSubset), so a bad one exits with status 2 before any
// work, like every other bad input.
#pragma once

#include <CLI/CLI.hpp>

#include <iostream>
#include <nlohmann/json.hpp>
#include <string>

#include "clps/ps/light_subset.hpp"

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

}  // namespace clps::cli
