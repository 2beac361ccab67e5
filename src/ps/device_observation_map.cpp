#include "clps/ps/device_observation_map.hpp"

#include <CL/cl.h>

#include <algorithm>
#include <numeric>

namespace clps::ps {
namespace {

std::string options(const MapGeometry& g) { return "-DOBS_W=" + std::to_string(g.w) + " -DOBS_B=" + std::to_string(g.b); }

// One work-item per map; the device table's observation_map.local (on CPUs a work-group is a loop
// over its items, so a small one is enough).
size_t localSize(const cl::Context& ctx) { return ctx.params().observationMap.local; }

}  // namespace

DeviceObservationMaps::DeviceObservationMaps(cl::Context& ctx, const PhotometricData& data, const MapGeometry& geometry)
    : ctx_(ctx), geometry_(geometry), width_(data.width), height_(data.height), numLights_(data.numLights()),
      lights_(data.lights) {
  data.checkConsistent();
  if (geometry.w < 2 || geometry.b < 1 || geometry.b % 2 == 0)
    throw Error("observation maps: need w >= 2 and an odd b, got w = " + std::to_string(geometry.w) + ", b = " +
                std::to_string(geometry.b));
  const size_t px = data.pixels();
  std::vector<float> transposed(px * numLights_);
  for (int j = 0; j < numLights_; ++j) {
    const float* src = data.images.data() + j * px;
    for (size_t p = 0; p < px; ++p) transposed[p * numLights_ + j] = src[p];
  }
  values_ = cl::Buffer(ctx, transposed.size() * sizeof(float), CL_MEM_READ_ONLY);
  values_.write(transposed);
  mask_ = cl::Buffer(ctx, px, CL_MEM_READ_ONLY);
  mask_.write(data.mask.data(), px);
  lightIndex_ = cl::Buffer(ctx, std::max(1, numLights_) * sizeof(int) * 1, CL_MEM_READ_ONLY);
  cells_ = cl::Buffer(ctx, std::max(1, numLights_) * sizeof(int), CL_MEM_READ_ONLY);
  patchKernel_ = ctx.kernel("observation_map", "obs_patches", options(geometry));
  tileKernel_ = ctx.kernel("observation_map", "obs_tile", options(geometry));
  setLights({});
}

void DeviceObservationMaps::setLights(const ViewRotation& rotation, const std::vector<int>& subset) {
  std::vector<int> active = subset;
  if (active.empty()) {
    active.resize(numLights_);
    std::iota(active.begin(), active.end(), 0);
  }
  const auto all = lightCells(lights_, geometry_.w, rotation);
  std::vector<int> cells;
  for (int j : active) {
    if (j < 0 || j >= numLights_) throw Error("observation maps: light index " + std::to_string(j) + " out of range");
    cells.push_back(all[j]);
  }
  if (active.size() * sizeof(int) > lightIndex_.bytes()) {
    lightIndex_ = cl::Buffer(ctx_, active.size() * sizeof(int), CL_MEM_READ_ONLY);
    cells_ = cl::Buffer(ctx_, active.size() * sizeof(int), CL_MEM_READ_ONLY);
  }
  lightIndex_.write(active);
  cells_.write(cells);
  active_ = static_cast<int>(active.size());
}

cl::Event DeviceObservationMaps::patches(const std::vector<std::array<int, 2>>& centres, const ViewRotation& rotation,
                                         cl::Buffer& out) {
  const size_t n = centres.size();
  const size_t maps = n * geometry_.b * geometry_.b;
  if (n == 0) throw Error("observation maps: no centres");
  if (out.bytes() < maps * geometry_.mapFloats() * sizeof(float))
    throw Error("observation maps: output buffer too small for " + std::to_string(n) + " patches");
  if (n > centresCapacity_) {
    centresCapacity_ = std::max(n, 2 * centresCapacity_);
    centres_ = cl::Buffer(ctx_, centresCapacity_ * sizeof(cl_int2), CL_MEM_READ_ONLY);
  }
  std::vector<cl_int2> c(n);
  for (size_t i = 0; i < n; ++i) c[i] = cl_int2{{centres[i][0], centres[i][1]}};
  centres_.write(c.data(), n * sizeof(cl_int2));
  patchKernel_.setArgs(out, values_, mask_, height_, width_, numLights_, lightIndex_, cells_, active_, centres_,
                       static_cast<int>(n), static_cast<float>(rotation.c), static_cast<float>(rotation.s));
  return cl::launch(ctx_, patchKernel_, maps, localSize(ctx_));
}

std::vector<float> DeviceObservationMaps::patches(const std::vector<std::array<int, 2>>& centres,
                                                  const ViewRotation& rotation) {
  cl::Buffer out(ctx_, centres.size() * geometry_.patchFloats() * sizeof(float));
  patches(centres, rotation, out).wait();
  return out.readAll<float>();
}

cl::Event DeviceObservationMaps::tile(int y0, int x0, int tileH, int tileW, double centreRow, double centreCol,
                                      const ViewRotation& rotation, cl::Buffer& out) {
  if (tileH <= 0 || tileW <= 0) throw Error("observation maps: empty tile");
  const size_t maps = static_cast<size_t>(tileH) * tileW;
  if (out.bytes() < maps * geometry_.mapFloats() * sizeof(float)) throw Error("observation maps: output buffer too small for the tile");
  tileKernel_.setArgs(out, values_, mask_, height_, width_, numLights_, lightIndex_, cells_, active_, y0, x0, tileH,
                      tileW, static_cast<float>(centreRow), static_cast<float>(centreCol),
                      static_cast<float>(rotation.c), static_cast<float>(rotation.s));
  return cl::launch(ctx_, tileKernel_, maps, localSize(ctx_));
}

}  // namespace clps::ps
