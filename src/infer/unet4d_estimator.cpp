#include "clps/infer/unet4d_estimator.hpp"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <map>
#include <memory>
#include <numeric>

#include "clps/nn/heatmap.hpp"
#include "clps/nn/unet4d.hpp"
#include "clps/ps/device_observation_map.hpp"
#include "clps/runtime/error.hpp"

namespace clps::infer {

std::string defaultModelPath(const std::string& shipped) {
  if (const char* e = std::getenv("CLPS_MODEL"); e && *e) return e;
  return shipped;
}
namespace {

// Adds rotateAboutViewAxis(n, -t) to acc: the prediction made in the rotated frame, rotated back.
void accumulateRotatedBack(const float n[3], const ps::ViewRotation& r, double* acc) {
  acc[0] += r.c * n[0] + r.s * n[1];
  acc[1] += -r.s * n[0] + r.c * n[1];
  acc[2] += n[2];
}

void normaliseInto(const std::vector<double>& sum, std::vector<float>& out) {
  for (size_t i = 0; i + 2 < sum.size(); i += 3) {
    const double len = std::sqrt(sum[i] * sum[i] + sum[i + 1] * sum[i + 1] + sum[i + 2] * sum[i + 2]);
    if (len > 0)
      for (int k = 0; k < 3; ++k) out[i + k] = static_cast<float>(sum[i + k] / len);
  }
}

void checkInput(const ps::PhotometricData& data) {
  data.checkConsistent();
  if (data.maskedPixels() == 0) throw clps::Error(data.name + ": the mask is empty");
}

// The masked pixels on the estimation grid (UNet4dOptions::pixelStride), row-major.
std::vector<std::array<int, 2>> estimatedPixels(const ps::PhotometricData& data, int stride) {
  auto pixels = ps::maskedPixelList(data);
  if (stride > 1)
    pixels.erase(std::remove_if(pixels.begin(), pixels.end(),
                                [&](const std::array<int, 2>& p) { return !onPixelGrid(p[0], p[1], stride); }),
                 pixels.end());
  return pixels;
}

}  // namespace

// The distinct rotations of several ensembles in increasing angle, each with the ensembles it
// belongs to (the angle num/den of a turn, reduced, belongs to every K that den divides), and one
// running sum of rotated-back predictions per ensemble. Each sum adds its angles in increasing
// order, as a run of that K alone does.
struct UNet4dEstimator::Ensembles {
  struct Angle {
    ps::ViewRotation rot;
    std::vector<size_t> members;
  };
  std::vector<Angle> angles;
  std::vector<std::vector<double>> sums;

  Ensembles(const std::vector<int>& kTests, size_t pixels) {
    using Fraction = std::pair<int, int>;
    auto less = [](const Fraction& a, const Fraction& b) { return a.first * b.second < b.first * a.second; };
    std::map<Fraction, std::vector<size_t>, decltype(less)> byAngle(less);
    for (size_t e = 0; e < kTests.size(); ++e)
      for (int r = 0; r < kTests[e]; ++r) {
        const int g = std::gcd(r, kTests[e]);
        byAngle[{r / g, kTests[e] / g}].push_back(e);
      }
    for (const auto& [f, members] : byAngle)
      angles.push_back({ps::ViewRotation::ofDegrees(360.0 * f.first / f.second), members});
    sums.assign(kTests.size(), std::vector<double>(pixels * 3, 0.0));
  }
  // Adds the prediction `n` made under angle `a` for pixel index `px` to its ensembles' sums.
  void add(size_t a, size_t px, const float n[3]) {
    for (size_t e : angles[a].members) accumulateRotatedBack(n, angles[a].rot, &sums[e][3 * px]);
  }
};

UNet4dEstimator::UNet4dEstimator(cl::Context& ctx, const nn::ModelFile& model, UNet4dOptions options)
    : ctx_(ctx), model_(model), o_(options) {
  if (o_.rotations < 1) throw clps::Error("unet4d: the number of rotations must be >= 1");
  if (o_.tile < 1 || o_.batch < 1) throw clps::Error("unet4d: tile and batch sizes must be >= 1");
  if (o_.pixelStride < 1) throw clps::Error("unet4d: the pixel stride must be >= 1");
  model_.config.validate();
}

std::vector<float> UNet4dEstimator::estimate(const ps::PhotometricData& data, const Progress& progress,
                                             EstimateTiming* timing) {
  return estimateEnsembles(data, {o_.rotations}, progress, timing).front();
}

std::vector<std::vector<float>> UNet4dEstimator::estimateEnsembles(const ps::PhotometricData& data,
                                                                   const std::vector<int>& kTests,
                                                                   const Progress& progress, EstimateTiming* timing) {
  checkInput(data);
  if (kTests.empty()) throw clps::Error("unet4d: no K_test given");
  for (int k : kTests)
    if (k < 1) throw clps::Error("unet4d: the number of rotations must be >= 1, got " + std::to_string(k));
  EstimateTiming t;
  const auto start = std::chrono::steady_clock::now();
  Ensembles e(kTests, data.pixels());
  if (o_.perPatch)
    perPatch(data, e, progress, t);
  else
    fullyConvolutional(data, e, progress, t);
  // The decoder gives NaN for a non-finite heat-map and zero ("no answer") for a flat one: a model
  // whose output is either everywhere is broken, and its normals are no result.
  for (const auto& sum : e.sums) {
    size_t nonFinite = 0, answered = 0;
    for (size_t p = 0; p < data.pixels(); ++p) {
      const double* v = &sum[3 * p];
      nonFinite += !(std::isfinite(v[0]) && std::isfinite(v[1]) && std::isfinite(v[2]));
      answered += v[0] != 0 || v[1] != 0 || v[2] != 0;
    }
    if (nonFinite > 0)
      throw clps::Error("unet4d: the model's heat-maps are not finite (NaN or infinity) at " + std::to_string(nonFinite) +
                        " pixels: its weights are broken");
    if (answered == 0 && !estimatedPixels(data, o_.pixelStride).empty())
      throw clps::Error("unet4d: the model's heat-map is flat (no peak) at every pixel: its weights are degenerate");
  }
  std::vector<std::vector<float>> normals;
  for (const auto& sum : e.sums) {
    normals.emplace_back(data.pixels() * 3, 0.0f);
    normaliseInto(sum, normals.back());
  }
  t.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  if (timing) *timing = t;
  return normals;
}

void UNet4dEstimator::perPatch(const ps::PhotometricData& data, Ensembles& e, const Progress& progress,
                               EstimateTiming& timing) {
  const auto& cfg = model_.config;
  const ps::MapGeometry g{cfg.w, cfg.b};
  const auto pixels = estimatedPixels(data, o_.pixelStride);
  if (pixels.empty()) return;
  const int batch = static_cast<int>(std::min<size_t>(o_.batch, pixels.size()));
  ps::DeviceObservationMaps maps(ctx_, data, g);
  nn::UNet4d net(ctx_, cfg, batch, nn::UNet4d::Mode::Inference);
  net.setWeights(model_.weights);
  nn::HeatmapDecoder decoder(ctx_, batch, cfg.w, o_.decoding);
  cl::Buffer input(ctx_, net.inputCount() * sizeof(float));
  cl::Buffer predicted(ctx_, static_cast<size_t>(batch) * 3 * sizeof(float));
  const size_t batchesPerRotation = (pixels.size() + batch - 1) / batch, total = batchesPerRotation * e.angles.size();
  size_t done = 0;
  for (size_t a = 0; a < e.angles.size(); ++a) {
    const auto& rot = e.angles[a].rot;
    maps.setLights(rot);
    for (size_t startPixel = 0; startPixel < pixels.size(); startPixel += batch) {
      std::vector<std::array<int, 2>> centres(pixels.begin() + startPixel,
                                              pixels.begin() + std::min(pixels.size(), startPixel + batch));
      const size_t n = centres.size();
      centres.resize(batch, centres.back());  // pad the last batch with a repeated pixel
      maps.patches(centres, rot, input);
      net.forward(input);
      decoder.decode(net.heatmap(), predicted);
      const auto out = predicted.read<float>(static_cast<size_t>(batch) * 3);
      for (size_t i = 0; i < n; ++i) {
        const size_t px = static_cast<size_t>(centres[i][0]) * data.width + centres[i][1];
        e.add(a, px, &out[3 * i]);
      }
      timing.networkPixels += batch;
      if (progress) progress(++done, total);
    }
  }
}

namespace {

// One rotation's sampling grid. The rotated image is sampled on the integer grid q (rows y0 ..
// y0+gh-1, columns x0 .. x0+gw-1) about the image centre (cr, cc); original = centre + M (q - centre).
struct RotationPlan {
  ps::ViewRotation rot;
  int y0 = 0, x0 = 0, gh = 0, gw = 0;
  std::vector<uint8_t> needed;              // grid points some pixel's interpolation weighs above zero
  std::vector<uint8_t> valid;               // grid points whose source position is inside the mask
  std::vector<std::array<int, 2>> tiles;    // T x T tiles (top-left grid offsets) holding a needed point
  // Grid position of the original pixel (row, col): the inverse of the sampling map.
  std::array<double, 2> gridPosition(int row, int col, double cr, double cc) const {
    const double dr = row - cr, dc = col - cc;
    return {cr - rot.s * dc + rot.c * dr, cc + rot.c * dc + rot.s * dr};
  }
};

RotationPlan planRotation(const ps::PhotometricData& data, const std::vector<std::array<int, 2>>& pixels,
                          const ps::ViewRotation& rot, double cr, double cc, int T) {
  RotationPlan p;
  p.rot = rot;
  std::vector<std::array<double, 2>> q(pixels.size());
  double minR = 1e30, maxR = -1e30, minC = 1e30, maxC = -1e30;
  for (size_t i = 0; i < pixels.size(); ++i) {
    q[i] = p.gridPosition(pixels[i][0], pixels[i][1], cr, cc);
    minR = std::min(minR, q[i][0]), maxR = std::max(maxR, q[i][0]);
    minC = std::min(minC, q[i][1]), maxC = std::max(maxC, q[i][1]);
  }
  p.y0 = static_cast<int>(std::floor(minR)), p.x0 = static_cast<int>(std::floor(minC));
  p.gh = static_cast<int>(std::floor(maxR)) + 2 - p.y0, p.gw = static_cast<int>(std::floor(maxC)) + 2 - p.x0;
  p.needed.assign(static_cast<size_t>(p.gh) * p.gw, 0);
  // The grid points each pixel's bilinear interpolation gives a weight above zero (at
  // multiples of 90 degrees, the one point it falls on).
  for (const auto& [qr, qc] : q) {
    const double fr = std::floor(qr), fc = std::floor(qc);
    const int iy = static_cast<int>(fr) - p.y0, ix = static_cast<int>(fc) - p.x0;
    for (int dy = 0; dy < (qr > fr ? 2 : 1); ++dy)
      for (int dx = 0; dx < (qc > fc ? 2 : 1); ++dx) p.needed[static_cast<size_t>(iy + dy) * p.gw + ix + dx] = 1;
  }
  // A grid point's prediction is usable when its source position is inside the mask.
  const double c = rot.c, s = rot.s;
  p.valid.assign(p.needed.size(), 0);
  for (int gy = 0; gy < p.gh; ++gy)
    for (int gx = 0; gx < p.gw; ++gx) {
      const double dr = p.y0 + gy - cr, dc = p.x0 + gx - cc;
      const long col = std::lround(cc + c * dc - s * dr), row = std::lround(cr + s * dc + c * dr);
      p.valid[static_cast<size_t>(gy) * p.gw + gx] = data.inMask(static_cast<int>(row), static_cast<int>(col));
    }
  for (int ty = 0; ty < p.gh; ty += T)
    for (int tx = 0; tx < p.gw; tx += T) {
      bool any = false;
      for (int y = ty; y < std::min(ty + T, p.gh) && !any; ++y)
        for (int x = tx; x < std::min(tx + T, p.gw) && !any; ++x) any = p.needed[static_cast<size_t>(y) * p.gw + x];
      if (any) p.tiles.push_back({ty, tx});
    }
  return p;
}

// The U-Net works per grid point, so it runs on the points some pixel needs only (a tile's
// others, off the mask or past the grid, were 22% of its work on DiLiGenT's ball at tile 24):
// each tile's needed feature rows are gathered, run by run, and the U-Net runs when it holds a
// full batch of T * T, and on the rest at the end of a rotation (flush).
class GatheredUnet {
 public:
  GatheredUnet(cl::Context& ctx, nn::UNet4d& net, nn::HeatmapDecoding decoding, EstimateTiming& timing,
               nn::StepTimer& stages)
      : net_(net),
        rowBytes_(static_cast<size_t>(net.config().w) * net.config().w * net.config().f * sizeof(float)),
        decoder_(ctx, net.batch(), net.config().w, decoding),
        gathered_(ctx, net.inputCount() * sizeof(float)),
        predicted_(ctx, static_cast<size_t>(net.batch()) * 3 * sizeof(float)),
        timing_(timing),
        stages_(stages) {
    gathered_.fillZero();  // a rotation's last batch is not full: its unused rows stay finite
    gatheredAt_.reserve(net.batch());
  }
  // The needed rows of one T x T tile of features (the front's output) at grid offset (ty, tx);
  // predictions land in `grid` [gh][gw][3].
  void addTile(const cl::Buffer& features, const RotationPlan& p, int ty, int tx, int T, std::vector<float>& grid) {
    const size_t batch = static_cast<size_t>(net_.batch()), rowBytes = rowBytes_;
    for (int y = 0; y < T && ty + y < p.gh; ++y) {
      const size_t gridRow = static_cast<size_t>(ty + y) * p.gw + tx;
      const int xEnd = std::min(T, p.gw - tx);
      for (int x = 0; x < xEnd;) {
        if (!p.needed[gridRow + x]) {
          ++x;
          continue;
        }
        int runEnd = x;
        while (runEnd < xEnd && p.needed[gridRow + runEnd] && gatheredAt_.size() + (runEnd - x) < batch) ++runEnd;
        // Same in-order queue: the copy completes before the next tile overwrites `features`.
        stages_.run("gather", "", [&] {
          gathered_.copyFrom(features, (runEnd - x) * rowBytes, (static_cast<size_t>(y) * T + x) * rowBytes,
                             gatheredAt_.size() * rowBytes);
        });
        for (int i = x; i < runEnd; ++i) gatheredAt_.push_back(gridRow + i);
        if (gatheredAt_.size() == batch) flush(grid);
        x = runEnd;
      }
    }
  }
  // Runs the U-Net on the rows gathered so far.
  void flush(std::vector<float>& grid) {
    if (gatheredAt_.empty()) return;
    stages_.run("U-Net", "", [&] { net_.forward(gathered_); });
    stages_.run("decode", "", [&] { decoder_.decode(net_.heatmap(), predicted_); });
    std::vector<float> out;
    stages_.run("read predictions", "", [&] { out = predicted_.read<float>(gatheredAt_.size() * 3); });
    for (size_t i = 0; i < gatheredAt_.size(); ++i) std::copy_n(&out[3 * i], 3, &grid[3 * gatheredAt_[i]]);
    timing_.networkPixels += static_cast<long long>(net_.batch());
    gatheredAt_.clear();
  }

 private:
  nn::UNet4d& net_;
  size_t rowBytes_;  // one grid point's features [w][w][f]
  nn::HeatmapDecoder decoder_;
  cl::Buffer gathered_, predicted_;
  std::vector<size_t> gatheredAt_;  // grid index of each gathered row
  EstimateTiming& timing_;
  nn::StepTimer& stages_;
};

// Each pixel's prediction under plan p: bilinear interpolation of the grid's normals at its
// rotated position, over the neighbours whose source is in the mask (all four when none is).
void addInterpolated(const RotationPlan& p, const std::vector<float>& grid, const std::vector<std::array<int, 2>>& pixels,
                     double cr, double cc, int width, size_t angle, const std::function<void(size_t, size_t, const float*)>& add) {
  for (const auto& pixel : pixels) {
    const auto q = p.gridPosition(pixel[0], pixel[1], cr, cc);
    const double qr = q[0] - p.y0, qc = q[1] - p.x0;
    const int iy = static_cast<int>(std::floor(qr)), ix = static_cast<int>(std::floor(qc));
    const double fy = qr - iy, fx = qc - ix;
    float n[3] = {0, 0, 0};
    double wsum = 0;
    for (int pass = 0; pass < 2 && wsum == 0; ++pass)  // pass 1: ignore validity (no valid neighbour)
      for (int dy = 0; dy < 2; ++dy)
        for (int dx = 0; dx < 2; ++dx) {
          const size_t gi = static_cast<size_t>(iy + dy) * p.gw + ix + dx;
          const double wgt = (dy ? fy : 1 - fy) * (dx ? fx : 1 - fx);
          if (wgt <= 0 || (pass == 0 && !p.valid[gi])) continue;
          for (int k = 0; k < 3; ++k) n[k] += static_cast<float>(wgt * grid[3 * gi + k]);
          wsum += wgt;
        }
    const double len = std::sqrt(double(n[0]) * n[0] + double(n[1]) * n[1] + double(n[2]) * n[2]);
    if (len > 0) {
      for (auto& v : n) v = static_cast<float>(v / len);
      add(angle, static_cast<size_t>(pixel[0]) * width + pixel[1], n);
    }
  }
}

}  // namespace

void UNet4dEstimator::fullyConvolutional(const ps::PhotometricData& data, Ensembles& e, const Progress& progress,
                                         EstimateTiming& timing) {
  const auto& cfg = model_.config;
  const int T = o_.tile, pairs = (cfg.b - 1) / 2, inSide = T + 2 * pairs;
  const auto pixels = estimatedPixels(data, o_.pixelStride);
  if (pixels.empty()) return;
  ps::DeviceObservationMaps maps(ctx_, data, ps::MapGeometry{cfg.w, cfg.b});
  nn::UNet4d net(ctx_, cfg, T * T, nn::UNet4d::Mode::FeaturesInference);
  net.setWeights(model_.weights);
  // The 4D front over one tile, on the network's weights: [inSide][inSide][w][w] -> [T][T][w][w][f].
  nn::Front4d front(ctx_, cfg, 1, inSide, false, net.layerParams());
  cl::Buffer tileMaps(ctx_, front.inputCount() * sizeof(float));
  nn::StepTimer stages(ctx_);
  stages.reset(o_.profileStages);
  net.setProfiling(o_.profileStages);
  GatheredUnet unet(ctx_, net, o_.decoding, timing, stages);

  // An integer centre keeps rotations by multiples of 90 degrees exact index permutations.
  const double cr = std::floor((data.height - 1) / 2.0), cc = std::floor((data.width - 1) / 2.0);
  std::vector<RotationPlan> plans;
  size_t totalTiles = 0, done = 0;  // counted first for the progress line
  std::vector<double> planSeconds;
  for (const auto& angle : e.angles) {
    const auto t0 = std::chrono::steady_clock::now();
    stages.run("plan rotation (host)", "", [&] { plans.push_back(planRotation(data, pixels, angle.rot, cr, cc, T)); });
    planSeconds.push_back(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
    totalTiles += plans.back().tiles.size();
  }
  for (size_t a = 0; a < plans.size(); ++a) {
    const auto t0 = std::chrono::steady_clock::now();
    const RotationPlan& p = plans[a];
    std::vector<float> grid(static_cast<size_t>(p.gh) * p.gw * 3, 0.0f);
    stages.run("observation maps", "", [&] { maps.setLights(p.rot); });
    for (const auto& [ty, tx] : p.tiles) {
      stages.run("observation maps", "",
                 [&] { maps.tile(p.y0 + ty - pairs, p.x0 + tx - pairs, inSide, inSide, cr, cc, p.rot, tileMaps); });
      front.forward(tileMaps, &stages);
      unet.addTile(front.output(), p, ty, tx, T, grid);
      if (progress) progress(++done, totalTiles);
    }
    unet.flush(grid);
    stages.run("interpolate and blend (host)", "", [&] {
      addInterpolated(p, grid, pixels, cr, cc, data.width, a,
                      [&](size_t angle, size_t px, const float* n) { e.add(angle, px, n); });
    });
    timing.frontPixels += static_cast<long long>(p.tiles.size()) * T * T;
    timing.rotationSeconds.push_back(planSeconds[a] +
                                     std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
  }
  timing.stages = stages.times();
  timing.unetLayers = net.stepTimes();
}

}  // namespace clps::infer
