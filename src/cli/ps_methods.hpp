// The normal-estimation methods clps-infer and clps-eval offer, in one table so both tools agree.
// To add a method (issue 6: "unet4d" with --model FILE), add its options to MethodOptions and
// addMethodOptions, and one entry to methodTable(); link the tools with the area it needs.
#pragma once

#include <CLI/CLI.hpp>

#include <functional>
#include <string>
#include <vector>

#include "clps/ps/classical.hpp"
#include "clps/runtime/error.hpp"

namespace clps::cli {

struct MethodOptions {
  std::string method = "lstsq";
  std::string device;  // for methods that run on an OpenCL device
  ps::RobustOptions robust;
};

struct Method {
  std::string name, description;
  std::function<std::vector<float>(const ps::PhotometricData&, const MethodOptions&)> solve;
};

inline const std::vector<Method>& methodTable() {
  static const std::vector<Method> table = {
      {"lstsq", "Lambertian least squares over all lights (Woodham 1980)",
       [](const ps::PhotometricData& d, const MethodOptions&) { return ps::solveLeastSquares(d); }},
      {"robust", "least squares after discarding each pixel's darkest and brightest observations",
       [](const ps::PhotometricData& d, const MethodOptions& o) { return ps::solveRobust(d, o.robust); }},
  };
  return table;
}

inline const Method& findMethod(const std::string& name) {
  std::string names;
  for (const auto& m : methodTable()) {
    if (m.name == name) return m;
    names += (names.empty() ? "" : ", ") + m.name;
  }
  throw clps::Error("unknown method '" + name + "' (available: " + names + ")");
}

inline void addMethodOptions(CLI::App& app, MethodOptions& o) {
  std::string help = "normal estimation method:";
  for (const auto& m : methodTable()) help += " " + m.name + " (" + m.description + ");";
  app.add_option("-m,--method", o.method, help)->capture_default_str();
  app.add_option("--robust-dark", o.robust.dropDarkest, "robust: fraction of each pixel's darkest observations dropped")
      ->capture_default_str()->check(CLI::Range(0.0, 0.95));
  app.add_option("--robust-bright", o.robust.dropBrightest, "robust: fraction of each pixel's brightest observations dropped")
      ->capture_default_str()->check(CLI::Range(0.0, 0.95));
}

}  // namespace clps::cli
