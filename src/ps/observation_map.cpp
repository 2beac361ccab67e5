#include "clps/ps/observation_map.hpp"

#include <algorithm>
#include <cmath>

#include "clps/runtime/error.hpp"

namespace clps::ps {

size_t PhotometricData::maskedPixels() const {
  return static_cast<size_t>(std::count_if(mask.begin(), mask.end(), [](uint8_t m) { return m != 0; }));
}

void PhotometricData::checkConsistent() const {
  const std::string what = name.empty() ? std::string("photometric data") : name;
  if (width <= 0 || height <= 0) throw Error(what + ": empty image size");
  if (lights.size() % 3 != 0 || lights.empty()) throw Error(what + ": no lights");
  if (images.size() != static_cast<size_t>(numLights()) * pixels())
    throw Error(what + ": " + std::to_string(images.size()) + " image values for " + std::to_string(numLights()) +
                " lights of " + std::to_string(width) + " x " + std::to_string(height));
  if (mask.size() != pixels()) throw Error(what + ": mask size differs from the images");
  if (!normals.empty() && normals.size() != 3 * pixels()) throw Error(what + ": normal map size differs from the images");
  if (!rawImages.empty() && rawImages.size() != images.size()) throw Error(what + ": raw images differ in size from the images");
  if (!imageNumbers.empty() && imageNumbers.size() != static_cast<size_t>(numLights()))
    throw Error(what + ": " + std::to_string(imageNumbers.size()) + " image numbers for " + std::to_string(numLights()) + " lights");
}

ViewRotation ViewRotation::ofDegrees(double degrees) {
  // Exact quarter turns: cos(pi/2) is 6e-17 in double, which would move cells at rounding ties.
  const double turns = degrees / 90.0;
  if (turns == std::round(turns)) {
    const long q = ((static_cast<long>(std::round(turns)) % 4) + 4) % 4;
    static const double cs[4][2] = {{1, 0}, {0, 1}, {-1, 0}, {0, -1}};
    return {cs[q][0], cs[q][1]};
  }
  const double t = degrees * M_PI / 180.0;
  return {std::cos(t), std::sin(t)};
}

ViewRotation ViewRotation::ofAngle(double radians) { return ofDegrees(radians * 180.0 / M_PI); }

std::array<float, 3> rotateAboutViewAxis(const float d[3], const ViewRotation& r) {
  return {static_cast<float>(r.c * d[0] - r.s * d[1]), static_cast<float>(r.s * d[0] + r.c * d[1]), d[2]};
}

int cellOf(double dx, double dy, int w) {
  const double half = (w - 1) / 2.0;
  const int u = std::clamp(static_cast<int>(std::round((dx + 1) * half)), 0, w - 1);
  const int v = std::clamp(static_cast<int>(std::round((dy + 1) * half)), 0, w - 1);
  return v * w + u;
}

std::vector<int> lightCells(const std::vector<float>& lights, int w, const ViewRotation& r) {
  const size_t n = lights.size() / 3;
  std::vector<int> cells(n);
  for (size_t j = 0; j < n; ++j) {
    const double x = lights[3 * j], y = lights[3 * j + 1];
    cells[j] = cellOf(r.c * x - r.s * y, r.s * x + r.c * y, w);
  }
  return cells;
}

void buildObservationMap(const float* values, const int* cells, int numLights, int w, float* out) {
  std::fill(out, out + static_cast<size_t>(w) * w, 0.0f);
  for (int j = 0; j < numLights; ++j) out[cells[j]] = values[j];
}

void pixelObservationMap(const PhotometricData& data, int row, int col, const MapGeometry& g, const ViewRotation& r,
                         float* out) {
  const int n = data.numLights();
  if (!data.inMask(row, col)) {
    std::fill(out, out + g.mapFloats(), 0.0f);
    return;
  }
  std::vector<float> values(n);
  for (int j = 0; j < n; ++j) values[j] = data.value(j, row, col);
  const auto cells = lightCells(data.lights, g.w, r);
  buildObservationMap(values.data(), cells.data(), n, g.w, out);
}

namespace {

// Keys' cubic convolution kernel, a = -0.5 (Catmull-Rom): interpolating, weights (0, 1, 0, 0) at
// an integer position. Weights of taps at offsets -1, 0, 1, 2 for fraction f in [0, 1).
void cubicWeights(double f, double w[4]) {
  const double a = -0.5;
  auto near = [&](double x) { return ((a + 2) * x - (a + 3)) * x * x + 1; };       // |x| <= 1
  auto far = [&](double x) { return ((a * x - 5 * a) * x + 8 * a) * x - 4 * a; };  // 1 < |x| < 2
  w[0] = far(1 + f);
  w[1] = near(f);
  w[2] = near(1 - f);
  w[3] = far(2 - f);
}

}  // namespace

bool sampleLightValues(const PhotometricData& data, double col, double row, float* values) {
  const int nr = static_cast<int>(std::lround(row)), nc = static_cast<int>(std::lround(col));
  if (!data.inMask(nr, nc)) return false;
  const int n = data.numLights();
  const double r0 = std::floor(row), c0 = std::floor(col);
  const double fr = row - r0, fc = col - c0;
  const size_t plane = data.pixels();
  if (fr == 0 && fc == 0) {  // an exact pixel: no interpolation (identity and quarter turns)
    const size_t at = static_cast<size_t>(nr) * data.width + nc;
    for (int j = 0; j < n; ++j) values[j] = data.images[j * plane + at];
    return true;
  }
  double wr[4], wc[4];
  cubicWeights(fr, wr);
  cubicWeights(fc, wc);
  size_t offsets[16];
  double weights[16];
  for (int a = 0; a < 4; ++a) {
    const int rr = std::clamp(static_cast<int>(r0) - 1 + a, 0, data.height - 1);
    for (int b = 0; b < 4; ++b) {
      const int cc = std::clamp(static_cast<int>(c0) - 1 + b, 0, data.width - 1);
      offsets[4 * a + b] = static_cast<size_t>(rr) * data.width + cc;
      weights[4 * a + b] = wr[a] * wc[b];
    }
  }
  for (int j = 0; j < n; ++j) {
    const float* img = data.images.data() + j * plane;
    double sum = 0;
    for (int t = 0; t < 16; ++t) sum += weights[t] * img[offsets[t]];
    values[j] = static_cast<float>(sum);
  }
  return true;
}

SamplePosition patchSamplePosition(int py, int px, int i, int k, int b, const ViewRotation& r) {
  const double dc = k - b / 2, dr = i - b / 2;
  return {px + r.c * dc - r.s * dr, py + r.s * dc + r.c * dr};
}

namespace {

// Builds maps at image positions with a fixed set of active lights (all, or a subset).
class MapWriter {
 public:
  MapWriter(const PhotometricData& data, const MapGeometry& g, const ViewRotation& r, const std::vector<int>& subset)
      : data_(data), g_(g), values_(data.numLights()) {
    const int n = data.numLights();
    const std::vector<int> all = lightCells(data.lights, g.w, r);
    if (subset.empty()) {
      active_.resize(n);
      for (int j = 0; j < n; ++j) active_[j] = j;
    } else {
      active_ = subset;
    }
    for (int j : active_) {
      if (j < 0 || j >= n) throw Error("observation map: light index " + std::to_string(j) + " out of range");
      cells_.push_back(all[j]);
    }
    activeValues_.resize(active_.size());
  }
  void write(double col, double row, float* map) {
    if (!sampleLightValues(data_, col, row, values_.data())) {
      std::fill(map, map + g_.mapFloats(), 0.0f);
      return;
    }
    for (size_t s = 0; s < active_.size(); ++s) activeValues_[s] = values_[active_[s]];
    buildObservationMap(activeValues_.data(), cells_.data(), static_cast<int>(cells_.size()), g_.w, map);
  }

 private:
  const PhotometricData& data_;
  MapGeometry g_;
  std::vector<int> active_, cells_;
  std::vector<float> values_, activeValues_;
};

}  // namespace

void buildPatch(const PhotometricData& data, int row, int col, const MapGeometry& g, const ViewRotation& r, float* out,
                const std::vector<int>& lightSubset) {
  MapWriter writer(data, g, r, lightSubset);
  for (int i = 0; i < g.b; ++i)
    for (int k = 0; k < g.b; ++k) {
      const SamplePosition p = patchSamplePosition(row, col, i, k, g.b, r);
      writer.write(p.col, p.row, out + (static_cast<size_t>(i) * g.b + k) * g.mapFloats());
    }
}

void tileObservationMaps(const PhotometricData& data, int y0, int x0, int tileH, int tileW, double centreRow,
                         double centreCol, const MapGeometry& g, const ViewRotation& r, float* out,
                         const std::vector<int>& lightSubset) {
  MapWriter writer(data, g, r, lightSubset);
  for (int ty = 0; ty < tileH; ++ty)
    for (int tx = 0; tx < tileW; ++tx) {
      const double dr = y0 + ty - centreRow, dc = x0 + tx - centreCol;
      writer.write(centreCol + r.c * dc - r.s * dr, centreRow + r.s * dc + r.c * dr,
                   out + (static_cast<size_t>(ty) * tileW + tx) * g.mapFloats());
    }
}

std::vector<std::array<int, 2>> maskedPixelList(const PhotometricData& data) {
  std::vector<std::array<int, 2>> out;
  out.reserve(data.maskedPixels());
  for (int r = 0; r < data.height; ++r)
    for (int c = 0; c < data.width; ++c)
      if (data.mask[static_cast<size_t>(r) * data.width + c]) out.push_back({r, c});
  return out;
}

}  // namespace clps::ps
