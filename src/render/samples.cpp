#include "clps/render/samples.hpp"

#include <algorithm>
#include <cmath>

#include "clps/render/mesh_samples.hpp"

namespace clps::render {
namespace {

template <class Keep>
void keepIf(std::vector<int>& v, Keep keep) {
  v.erase(std::remove_if(v.begin(), v.end(), [&](int j) { return !keep(j); }), v.end());
}

}  // namespace

void Augmentation::useAllLights() {
  minAngle = maxAngle = 90;
  minLights = maxLights = denseMinLights = 1 << 20;
  oneSidedChance = clusteredChance = spreadChance = sparseChance = 0;
}

std::vector<int> spreadLights(const std::vector<Vec3>& lights, const std::vector<int>& candidates, int count) {
  if (count >= static_cast<int>(candidates.size())) return candidates;
  std::vector<int> chosen;
  std::vector<float> nearest(candidates.size(), 3.0f);  // 1 - cos to the nearest chosen light (max 2)
  // A chosen candidate is not a candidate any more: a rig with repeated directions gives each
  // once (the repeats last) instead of the first one again.
  std::vector<bool> taken(candidates.size(), false);
  size_t next = 0;
  while (static_cast<int>(chosen.size()) < count) {
    chosen.push_back(candidates[next]);
    taken[next] = true;
    const Vec3& c = lights[candidates[next]];
    size_t far = candidates.size();
    for (size_t i = 0; i < candidates.size(); ++i) {
      if (taken[i]) continue;
      nearest[i] = std::min(nearest[i], 1 - lights[candidates[i]].dot(c));
      if (far == candidates.size() || nearest[i] > nearest[far]) far = i;
    }
    next = far;
  }
  return chosen;
}

AugmentationDraw drawAugmentation(Rng& rng, const std::vector<Vec3>& lights, const Augmentation& aug) {
  AugmentationDraw d;
  const int k = aug.rotations > 1 ? rng.uniformInt(0, aug.rotations - 1) : 0;
  d.rotation = ps::ViewRotation::ofDegrees(360.0 * k / std::max(1, aug.rotations));
  const int total = static_cast<int>(lights.size());
  const double cosMax = std::cos(rng.uniform(aug.minAngle, aug.maxAngle) * M_PI / 180);
  for (int j = 0; j < total; ++j)
    if (lights[j].z > cosMax) d.lights.push_back(j);
  // Own captures' rigs: the lights on one side of a line through the view axis (a lamp moved
  // around one half of the object), or a cluster around one light.
  const double selection = rng.uniform();
  if (selection < aug.oneSidedChance) {
    const double a = rng.uniform(0, 2 * M_PI), offset = rng.uniform(-0.1, 0.15);
    const float ux = static_cast<float>(std::cos(a)), uy = static_cast<float>(std::sin(a));
    keepIf(d.lights, [&](int j) { return ux * lights[j].x + uy * lights[j].y >= offset; });
  } else if (selection < aug.oneSidedChance + aug.clusteredChance && !d.lights.empty()) {
    const Vec3 centre = lights[d.lights[static_cast<size_t>(rng.uniform() * d.lights.size())]];
    const double cosRadius = std::cos(rng.uniform(10, 35) * M_PI / 180);
    keepIf(d.lights, [&](int j) { return lights[j].dot(centre) >= cosRadius; });
  }
  if (static_cast<int>(d.lights.size()) < std::min(aug.minLights, total)) {
    // Too few lights selected: the min(minLights, N) lights nearest the view axis instead.
    d.lights.resize(total);
    for (int j = 0; j < total; ++j) d.lights[j] = j;
    std::stable_sort(d.lights.begin(), d.lights.end(), [&](int a, int b) { return lights[a].z > lights[b].z; });
    d.lights.resize(std::min(aug.minLights, total));
  }
  for (size_t i = d.lights.size(); i > 1; --i) std::swap(d.lights[i - 1], d.lights[static_cast<size_t>(rng.uniform() * i)]);
  const int available = static_cast<int>(d.lights.size());
  const int hi = std::min(aug.maxLights, available);
  int n = 0;
  if (rng.chance(aug.sparseChance)) {
    const int lo = std::min(aug.minLights, available);
    n = std::clamp(static_cast<int>(std::lround(rng.logUniform(std::max(1, lo), std::max(1, hi)))), lo, hi);
  } else {
    n = rng.uniformInt(std::min(aug.denseMinLights, hi), hi);
  }
  if (n <= Augmentation::kMaxSpreadLights && rng.chance(aug.spreadChance))
    d.lights = spreadLights(lights, d.lights, n);  // the shuffle made the first light random
  else
    d.lights.resize(n);
  d.scale = rng.logUniform(aug.minScale, aug.maxScale);
  return d;
}

TrainingScene::TrainingScene(const SceneGenerator& gen, uint64_t sceneSeed) : gen_(gen) {
  const int channels = gen.sampling.colour ? 3 : 1;
  const int margin = SceneGenerator::kMargin;
  // A scene whose view holds too little surface is drawn again (deterministically).
  for (int attempt = 0;; ++attempt) {
    Rng rng(hashSeed(sceneSeed, 0x5ce7e, attempt));
    const SceneDescription scene = sampleScene(rng, gen.gridSize, gen.sampling);
    grid_ = rasterise(scene, gen.gridSize, gen.gridSize);
    candidates_.clear();
    for (int r = margin; r < gen.gridSize - margin; ++r)
      for (int c = margin; c < gen.gridSize - margin; ++c)
        if (grid_.mask[grid_.index(r, c)]) candidates_.push_back({r, c});
    if (candidates_.size() >= 16 || attempt >= 20) break;
  }
  if (candidates_.empty()) candidates_.push_back({gen.gridSize / 2, gen.gridSize / 2});
  width_ = grid_.width, height_ = grid_.height;
  Rng rng(hashSeed(sceneSeed, 0x11647));
  const int n = rng.uniformInt(gen.minLights, gen.maxLights);
  rendered_.directions = uniformHemisphere(n, rng.uniform(0, 2 * M_PI), gen.lightJitterDegrees, rng);
  const double ratio = rng.logUniform(1, gen.maxIntensityRatio);
  renderer_ = std::make_unique<SceneRenderer>(grid_, rendered_.directions, gen.render, channels);
  drawLightsAndSensor(rng, ratio);
}

TrainingScene::TrainingScene(const SceneGenerator& gen, uint64_t drawSeed, std::shared_ptr<const PooledMeshScene> pooled)
    : gen_(gen), pooled_(std::move(pooled)) {
  gen_.sampling.colour = false;
  candidates_ = pooled_->candidates;
  width_ = pooled_->render.width, height_ = pooled_->render.height;
  rendered_.directions = pooled_->lights;
  Rng rng(hashSeed(drawSeed, 0x11647));
  drawLightsAndSensor(rng, rng.logUniform(1, gen.maxIntensityRatio));
}

int TrainingScene::channels() const { return renderer_ ? renderer_->channels() : 1; }

bool TrainingScene::covered(int row, int col) const {
  if (row < 0 || col < 0 || row >= height_ || col >= width_) return false;
  return pooled_ ? pooled_->render.mask[pooled_->render.pixel(row, col)] != 0 : grid_.mask[grid_.index(row, col)] != 0;
}

Vec3 TrainingScene::normalAt(int row, int col) const {
  return pooled_ ? pooled_->render.normals[pooled_->render.pixel(row, col)] : grid_.normal[grid_.index(row, col)];
}

void TrainingScene::drawLightsAndSensor(Rng& rng, double intensityRatio) {
  const SceneGenerator& gen = gen_;
  const int channels = this->channels();
  const int n = static_cast<int>(rendered_.directions.size());
  rendered_.intensities = logUniformIntensities(n, intensityRatio, gen.sampling.colour, rng);
  written_ = rendered_;
  const double dirSigma = rng.uniform(0, gen.calibrationDirectionDegrees);
  const double intSigma = rng.uniform(0, gen.calibrationIntensity);
  for (int j = 0; j < n; ++j) {
    written_.directions[j] = perturbDirection(rendered_.directions[j], dirSigma, rng);
    if (written_.directions[j].z <= 0.01f) written_.directions[j] = rendered_.directions[j];
    for (int c = 0; c < 3; ++c)
      written_.intensities[j][c] = rendered_.intensities[j][c] * static_cast<float>(std::max(0.5, 1 + intSigma * rng.normal()));
  }
  meanIntensity_ = 0;
  for (const auto& in : rendered_.intensities) meanIntensity_ += (in[0] + in[1] + in[2]) / 3.0;
  meanIntensity_ /= n;
  ambient_ = static_cast<float>(rng.uniform(0, gen.maxAmbient));
  // Exposure: the median of a few candidate pixels' brightest values (any channel, under every
  // light) lands at `level` of full scale, so that dark materials beside bright ones keep only a
  // few grey levels, as in real captures; highlights above full scale saturate.
  exposureLevel_ = rng.logUniform(gen.minExposureLevel, gen.maxExposureLevel);
  std::vector<int> all(n);
  for (int j = 0; j < n; ++j) all[j] = j;
  std::vector<float> values(static_cast<size_t>(n) * channels);
  std::vector<double> brightest;
  const bool probeAll = static_cast<size_t>(gen.exposureProbePixels) >= candidates_.size();
  for (size_t p = 0; p < (probeAll ? candidates_.size() : static_cast<size_t>(gen.exposureProbePixels)); ++p) {
    const auto& rc = candidates_[probeAll ? p : static_cast<size_t>(rng.uniform() * candidates_.size())];
    sceneValues(rc[0], rc[1], all.data(), n, values.data());
    brightest.push_back(*std::max_element(values.begin(), values.end()));
  }
  std::nth_element(brightest.begin(), brightest.begin() + brightest.size() / 2, brightest.end());
  sensor_.exposure = exposureLevel_ / std::max(brightest[brightest.size() / 2], 1e-6);
  if (gen.noise) {
    sensor_.fullWell = rng.logUniform(2000, 50000);
    sensor_.readNoise = rng.logUniform(1e-4, 3e-3);
    sensor_.bits = rng.chance(gen.eightBitChance) ? 8 : 16;
  } else {
    sensor_.bits = 0;
    sensor_.saturate = false;
  }
}

void TrainingScene::sceneValues(int row, int col, const int* lights, int count, float* values) {
  if (pooled_) {
    const MeshRender& r = pooled_->render;
    const size_t p = r.pixel(row, col);
    const float* v = r.values.data() + p * r.lights;
    const float amb = ambient_ * static_cast<float>(meanIntensity_) * r.diffuseAlbedo[p][0];
    for (int t = 0; t < count; ++t) values[t] = rendered_.intensities[lights[t]][0] * v[lights[t]] + amb;
    return;
  }
  const int channels = renderer_->channels();
  renderer_->shadePixel(row, col, lights, count, values);
  const auto amb = renderer_->ambientAlbedo(row, col);
  for (int t = 0; t < count; ++t)
    for (int ch = 0; ch < channels; ++ch) {
      float& v = values[static_cast<size_t>(t) * channels + ch];
      v = rendered_.intensities[lights[t]][ch] * v + ambient_ * static_cast<float>(meanIntensity_) * amb[ch];
    }
}

void TrainingScene::readPixel(int row, int col, const int* lights, int count, Rng& rng, float* readings) {
  sceneValues(row, col, lights, count, readings);
  for (int i = 0; i < count * channels(); ++i) readings[i] = sensor_.apply(readings[i], rng);
}

void TrainingScene::makeSample(uint64_t sampleSeed, const ps::MapGeometry& g, const Augmentation& aug, float* maps,
                               float* normal) {
  Rng rng(sampleSeed);
  const auto centre = candidates_[static_cast<size_t>(rng.uniform() * candidates_.size())];
  const AugmentationDraw draw = drawAugmentation(rng, written_.directions, aug);
  const ps::ViewRotation rot = draw.rotation;
  const std::vector<int>& subset = draw.lights;
  const int count = static_cast<int>(subset.size());
  const double scale = draw.scale;
  // Crop around the centre, rendered under the subset.
  const bool quarter = rot.c == std::round(rot.c) && rot.s == std::round(rot.s);
  const int radius = quarter ? g.b / 2 : static_cast<int>(std::ceil(g.b / 2 * std::sqrt(2.0))) + 2;
  const int side = 2 * radius + 1;
  const int channels = this->channels();
  crop_.width = crop_.height = side;
  crop_.images.assign(static_cast<size_t>(count) * side * side, 0.0f);
  crop_.mask.assign(static_cast<size_t>(side) * side, 0);
  crop_.lights.resize(3 * static_cast<size_t>(count));
  for (int t = 0; t < count; ++t) {
    const Vec3& d = written_.directions[subset[t]];
    crop_.lights[3 * t] = d.x, crop_.lights[3 * t + 1] = d.y, crop_.lights[3 * t + 2] = d.z;
  }
  std::vector<float> readings(static_cast<size_t>(count) * channels);
  const size_t plane = static_cast<size_t>(side) * side;
  // The crop pixels buildPatch reads: the nearest pixel and the 16 bicubic taps of each rotated
  // neighbour position (all of them for quarter turns).
  std::vector<uint8_t> needed(plane, quarter ? 1 : 0);
  if (!quarter) {
    for (int i = 0; i < g.b; ++i)
      for (int kk = 0; kk < g.b; ++kk) {
        const auto pos = ps::patchSamplePosition(radius, radius, i, kk, g.b, rot);
        const int r0 = static_cast<int>(std::floor(pos.row)), c0 = static_cast<int>(std::floor(pos.col));
        for (int a = -1; a <= 2; ++a)
          for (int bb = -1; bb <= 2; ++bb) {
            const int rr = std::clamp(r0 + a, 0, side - 1), cc = std::clamp(c0 + bb, 0, side - 1);
            needed[static_cast<size_t>(rr) * side + cc] = 1;
          }
      }
  }
  for (int r = 0; r < side; ++r) {
    for (int c = 0; c < side; ++c) {
      const int gr = centre[0] - radius + r, gc = centre[1] - radius + c;
      if (!covered(gr, gc)) continue;
      crop_.mask[static_cast<size_t>(r) * side + c] = 1;
      if (!needed[static_cast<size_t>(r) * side + c]) continue;
      readPixel(gr, gc, subset.data(), count, rng, readings.data());
      for (int t = 0; t < count; ++t) {
        const int j = subset[t];
        double grey = 0;
        for (int ch = 0; ch < channels; ++ch)
          grey += readings[static_cast<size_t>(t) * channels + ch] / sensor_.exposure / written_.intensities[j][ch];
        crop_.images[t * plane + static_cast<size_t>(r) * side + c] = static_cast<float>(scale * grey / channels);
      }
    }
  }
  ps::buildPatch(crop_, radius, radius, g, rot, maps);
  const Vec3 n = normalAt(centre[0], centre[1]);
  const float nn[3] = {n.x, n.y, n.z};
  const auto rn = ps::rotateAboutViewAxis(nn, rot);
  normal[0] = rn[0], normal[1] = rn[1], normal[2] = rn[2];
}

}  // namespace clps::render
