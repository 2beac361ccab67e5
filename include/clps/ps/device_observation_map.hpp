// Observation maps on the OpenCL device (kernels/observation_map.cl), the device counterpart of
// buildPatch / tileObservationMaps in observation_map.hpp (same formulas, same collision rule;
// tests/ps/test_observation_map_device.cpp compares them).
#pragma once

#include <array>
#include <vector>

#include "clps/ps/observation_map.hpp"
#include "clps/runtime/context.hpp"

namespace clps::ps {

class DeviceObservationMaps {
 public:
  // Uploads the object's values (transposed to [H][W][L]) and mask once.
  DeviceObservationMaps(cl::Context& ctx, const PhotometricData& data, const MapGeometry& geometry = {});

  const MapGeometry& geometry() const { return geometry_; }

  // Chooses the active lights (indices, in writing order; empty: all) and the rotation of the
  // light directions for the following calls. Cheap: uploads A cells and indices.
  void setLights(const ViewRotation& rotation, const std::vector<int>& subset = {});

  // Patches around `centres` ((row, col) pixels), [N][b][b][w][w] into `out` (at least N*b*b*w*w
  // floats), the sampling grid rotated by `rotation` (pass the same one as to setLights for a
  // consistent sample). Returns the kernel's event.
  cl::Event patches(const std::vector<std::array<int, 2>>& centres, const ViewRotation& rotation, cl::Buffer& out);
  // Convenience for tests: returns the patches on the host.
  std::vector<float> patches(const std::vector<std::array<int, 2>>& centres, const ViewRotation& rotation);

  // Dense tile [tileH][tileW][w][w] (see tileObservationMaps) into `out`.
  cl::Event tile(int y0, int x0, int tileH, int tileW, double centreRow, double centreCol, const ViewRotation& rotation,
                 cl::Buffer& out);

 private:
  cl::Context& ctx_;
  MapGeometry geometry_;
  int width_, height_, numLights_;
  std::vector<float> lights_;
  cl::Buffer values_, mask_, lightIndex_, cells_, centres_;
  int active_ = 0;
  size_t centresCapacity_ = 0;
  cl::Kernel patchKernel_, tileKernel_;
};

}  // namespace clps::ps
