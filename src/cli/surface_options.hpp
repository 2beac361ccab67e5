// The integration options clps-infer (--depth, --mesh) and clps-integrate share, in one place so
// both tools parse and check them alike (docs/integration.md).
#pragma once

#include <CLI/CLI.hpp>

#include <string>
#include <vector>

#include "clps/cli/app.hpp"
#include "clps/ps/integration.hpp"
#include "clps/runtime/error.hpp"

namespace clps::cli {

struct SurfaceOptions {
  std::string method = "bilateral";
  double k = 2;
  double focal = 0;
  std::vector<double> principal;  // column, row
  double shadedYaw = 0;           // depth_shaded.png's view, degrees about the vertical axis
};

inline void addSurfaceOptions(CLI::App& app, SurfaceOptions& o) {
  app.add_option("--integration", o.method, "normal integration: bilateral (keeps depth steps) or poisson")
      ->capture_default_str();
  app.add_option("--bilateral-k", o.k, "bilateral integration: sharpness of the edge weights")
      ->capture_default_str()->check(positiveNumber());
  app.add_option("--focal", o.focal, "perspective camera: focal length in pixels (default: orthographic)")
      ->check(positiveNumber());
  app.add_option("--principal", o.principal, "perspective camera: principal point column,row in pixels (default: the image centre)")
      ->delimiter(',')->expected(2)->check(finiteNumber());
  app.add_option("--shaded-yaw", o.shadedYaw, "depth_shaded.png seen turned by this angle about the vertical axis (degrees)")
      ->capture_default_str()->check(finiteNumber());
}

// Checked options (a bad method name is a clps::Error: exit 2 before any work).
inline ps::IntegrationOptions integrationOptions(const SurfaceOptions& o) {
  ps::IntegrationOptions r;
  r.method = ps::parseIntegrationMethod(o.method);
  r.k = o.k;
  r.camera.focal = o.focal;
  if (!o.principal.empty()) {
    if (o.focal <= 0) throw Error("--principal needs --focal (a perspective camera)");
    r.camera.cx = o.principal[0], r.camera.cy = o.principal[1];
  }
  return r;
}

}  // namespace clps::cli
