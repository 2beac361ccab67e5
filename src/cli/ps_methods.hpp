// The normal-estimation methods clps-infer and clps-eval offer, in one table so both tools agree.
// To add a method, add its options to MethodOptions and addMethodOptions, and one entry to
// methodTable(); link the tools with the area it needs (src/cli/CMakeLists.txt).
#pragma once

#include <CLI/CLI.hpp>

#include <cstdlib>
#include <filesystem>
#include <functional>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "clps/cli/app.hpp"
#include "clps/cli/decoder_option.hpp"
#include "clps/infer/unet4d_estimator.hpp"
#include "clps/ps/classical.hpp"
#include "clps/runtime/context.hpp"
#include "clps/runtime/device.hpp"
#include "clps/runtime/error.hpp"
#include "clps/util/paths.hpp"
#include "clps/util/progress.hpp"

namespace clps::cli {

struct MethodOptions {
  std::string method = "lstsq";
  std::string device;  // for methods that run on an OpenCL device
  ps::RobustOptions robust;
  std::string model;   // unet4d: weights file (empty: infer::defaultModelPath())
  infer::UNet4dOptions unet4d;
  std::vector<int> kTests{12};  // unet4d: one ensemble per value, computed in one pass (clps-eval)
  bool quiet = false;           // --quiet: no progress line, no per-object timing line

  // unet4d: the model, loaded once (before any input is read: a bad file fails fast), and the
  // device context; shared by every object a tool processes.
  struct Network {
    nn::ModelFile model;
    std::unique_ptr<cl::Context> ctx;
  };
  std::shared_ptr<Network> network;
};

inline std::string kTestList(const MethodOptions& o) {
  std::string s;
  for (int k : o.kTests) s += (s.empty() ? "" : ",") + std::to_string(k);
  return s;
}

// A method's result for one object: one normal map per variant of its settings. Only unet4d has
// several, one per --k-test value; variant i is described by describeMethod(o, j, i).
using Estimates = std::vector<std::vector<float>>;

inline size_t variantCount(const MethodOptions& o) { return o.method == "unet4d" ? o.kTests.size() : 1; }

// A name for variant i, for output folders ("" when the method has one variant).
inline std::string variantName(const MethodOptions& o, size_t i) {
  return variantCount(o) > 1 ? "k_test_" + std::to_string(o.kTests[i]) : "";
}

// The method and variant i for people: "lstsq", "unet4d K_test 12".
inline std::string methodLabel(const MethodOptions& o, size_t i = 0) {
  return o.method == "unet4d" ? o.method + " K_test " + std::to_string(o.kTests.at(i)) : o.method;
}

// Loads what `o.method` needs before the inputs are read (the unet4d model and device).
inline void prepareMethod(MethodOptions& o) {
  if (o.method != "unet4d" || o.network) return;
  if (o.model.empty()) o.model = infer::defaultModelPath();
  if (!paths::exists(o.model))
    throw clps::Error(o.model + ": no such model file (pass --model FILE, or set CLPS_MODEL)");
  auto net = std::make_shared<MethodOptions::Network>();
  net->model = nn::ModelFile::load(o.model);
  const auto choice = cl::selectDevice(o.device);
  std::cerr << "device: [" << choice.device.index << "] " << choice.device.label() << " (" << choice.reason << ")\n"
            << "model: " << o.model << " (" << net->model.config.describe() << ", step " << net->model.step << ", "
            << net->model.samplesSeen << " samples seen); K_test=" << kTestList(o) << "\n";
  net->ctx = std::make_unique<cl::Context>(choice.device);
  o.network = std::move(net);
}

// The method's settings that outputs record beside the method's name (stats.json, eval.json).
inline void describeMethod(const MethodOptions& o, nlohmann::json& j, size_t variant = 0) {
  if (!o.network) return;
  j["model"] = o.model;
  j["k_test"] = o.kTests.at(variant);
  j["per_patch"] = o.unet4d.perPatch;
  j["decoder"] = nn::decodingName(o.unet4d.decoding);
}

inline Estimates solveUNet4d(const ps::PhotometricData& d, const MethodOptions& o) {
  if (!o.network) throw clps::Error("unet4d: prepareMethod() was not called (a bug)");
  std::unique_ptr<Progress> bar;
  infer::EstimateTiming timing;
  auto normals = infer::UNet4dEstimator(*o.network->ctx, o.network->model, o.unet4d)
                     .estimateEnsembles(
                         d, o.kTests,
                         [&](size_t done, size_t total) {
                           if (!bar) bar = std::make_unique<Progress>(d.name + " unet4d tiles", total, !o.quiet);
                           bar->set(done);
                         },
                         &timing);
  bar.reset();
  if (!o.quiet)
    std::cerr << d.name << ": unet4d K_test=" << kTestList(o) << (o.unet4d.perPatch ? " per-patch" : "") << " in "
            << timing.seconds << " s (" << timing.networkPixels / timing.seconds << " network evaluations/s)\n";
  return normals;
}

struct Method {
  std::string name, description;
  std::function<Estimates(const ps::PhotometricData&, const MethodOptions&)> solve;
};

inline const std::vector<Method>& methodTable() {
  static const std::vector<Method> table = {
      {"lstsq", "Lambertian least squares over all lights (Woodham 1980)",
       [](const ps::PhotometricData& d, const MethodOptions&) { return Estimates{ps::solveLeastSquares(d)}; }},
      {"robust", "least squares after discarding each pixel's darkest and brightest observations",
       [](const ps::PhotometricData& d, const MethodOptions& o) { return Estimates{ps::solveRobust(d, o.robust)}; }},
      {"unet4d", "the 4D U-Net heat-map network (--model, --k-test), rotation ensemble of K_test views", solveUNet4d},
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

// `several`: --method takes one or more names (clps-eval: each method evaluated, side by side)
// into it; otherwise one, into o.method.
inline void addMethodOptions(CLI::App& app, MethodOptions& o, std::vector<std::string>* several = nullptr) {
  std::string help = several ? "normal estimation methods, one or more, each evaluated:" : "normal estimation method:";
  for (const auto& m : methodTable()) help += " " + m.name + " (" + m.description + ");";
  if (several) app.add_option("-m,--method", *several, help)->capture_default_str();
  else app.add_option("-m,--method", o.method, help)->capture_default_str();
  app.add_flag("-q,--quiet", o.quiet, "no progress lines on stderr (they are drawn only on a terminal; elsewhere one line per object)");
  app.add_option("--robust-dark", o.robust.dropDarkest, "robust: fraction of each pixel's darkest observations dropped")
      ->capture_default_str()->check(numberIn(0.0, 0.95));
  app.add_option("--robust-bright", o.robust.dropBrightest, "robust: fraction of each pixel's brightest observations dropped")
      ->capture_default_str()->check(numberIn(0.0, 0.95));
  app.add_option("--model", o.model, "unet4d: weights file (default: $CLPS_MODEL, else the shipped model)");
  app.add_option("--k-test", o.kTests, "unet4d: rotations averaged (K_test); clps-eval takes several (one pass)")
      ->capture_default_str()->check(integerIn(1, 4096));
  app.add_option("--tile", o.unet4d.tile, "unet4d: output pixels per tile side (memory grows with its square)")
      ->capture_default_str()->check(integerIn(1, 4096));
  app.add_flag("--per-patch", o.unet4d.perPatch, "unet4d: evaluate every patch through the whole network (slower; the definition)");
  addDecoderOption(app, o.unet4d.decoding,
                   "unet4d: heat-map decoding, com (the paper's 5x5 centre of mass) or log-parabola (unbiased on the target)");
}

}  // namespace clps::cli
