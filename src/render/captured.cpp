#include "clps/render/captured.hpp"

#include <algorithm>
#include <cmath>

#include "clps/ps/dataset_io.hpp"
#include "clps/render/lights.hpp"
#include "clps/render/random.hpp"
#include "clps/render/scene_io.hpp"
#include "clps/runtime/error.hpp"
#include "clps/util/paths.hpp"

namespace fs = std::filesystem;

namespace clps::render {
namespace {

bool isCyclesPsObject(const fs::path& p) { return paths::exists(p / "light.txt") && paths::exists(p / "gt_normal.tif"); }

void loadObject(const fs::path& p, std::vector<ps::PhotometricData>& out) {
  if (ps::isObjectFolder(p)) {
    out.push_back(ps::loadFolder(p));
    return;
  }
  std::vector<std::string> sets;
  for (const auto& e : paths::listFolder(p)) {
    const std::string name = e.filename().string();
    if (paths::isFolder(e) && name.rfind("images_", 0) == 0) sets.push_back(name);
  }
  std::sort(sets.begin(), sets.end());
  if (sets.empty()) throw clps::Error(p.string() + ": a CyclesPS object without images_<set>/ folders");
  for (const auto& set : sets) out.push_back(readCyclesPsObject(p, set));
}

}  // namespace

std::vector<ps::PhotometricData> CapturedObjects::load(const std::vector<fs::path>& paths) {
  std::vector<ps::PhotometricData> out;
  for (const auto& p : paths) {
    if (!paths::isFolder(p)) throw clps::Error(p.string() + ": not a folder");
    if (ps::isObjectFolder(p) || isCyclesPsObject(p)) {
      loadObject(p, out);
      continue;
    }
    std::vector<fs::path> children;
    for (const auto& e : paths::listFolder(p))
      if (paths::isFolder(e) && (ps::isObjectFolder(e) || isCyclesPsObject(e))) children.push_back(e);
    std::sort(children.begin(), children.end());
    if (children.empty())
      throw clps::Error(p.string() + ": no object folders (DiLiGenT or generic layout, or CyclesPS objects) in it");
    for (const auto& c : children) loadObject(c, out);
  }
  return out;
}

CapturedObjects::CapturedObjects(std::vector<ps::PhotometricData> objects, const Augmentation& aug)
    : objects_(std::move(objects)) {
  if (objects_.empty()) throw clps::Error("training data: no objects");
  for (size_t o = 0; o < objects_.size(); ++o) {
    const auto& d = objects_[o];
    d.checkConsistent();
    if (!d.hasNormals()) throw clps::Error(d.name + ": no ground-truth normals: a training object needs them");
    if (d.numLights() < aug.minLights)
      throw clps::Error(d.name + ": " + std::to_string(d.numLights()) + " lights, fewer than a training sample needs (" +
                        std::to_string(aug.minLights) + ")");
    std::vector<Vec3> directions(d.numLights());
    for (int j = 0; j < d.numLights(); ++j)
      directions[j] = Vec3(d.lights[3 * j], d.lights[3 * j + 1], d.lights[3 * j + 2]).normalized();
    lightDirections_.push_back(std::move(directions));
    for (int r = 0; r < d.height; ++r)
      for (int c = 0; c < d.width; ++c) {
        const size_t i = static_cast<size_t>(r) * d.width + c;
        const float* n = &d.normals[3 * i];
        if (d.mask[i] && n[0] * n[0] + n[1] * n[1] + n[2] * n[2] > 0.5f)
          candidates_.push_back({static_cast<int>(o), r, c});
      }
  }
  if (candidates_.empty()) throw clps::Error("training data: no masked pixel with a ground-truth normal in any object");
}

std::vector<std::string> CapturedObjects::names() const {
  std::vector<std::string> n;
  for (const auto& d : objects_) n.push_back(d.name);
  return n;
}

void CapturedObjects::makeSample(uint64_t sampleSeed, const ps::MapGeometry& g, const Augmentation& aug, float* maps,
                                 float* normal) const {
  Rng rng(sampleSeed);
  const auto& [o, row, col] = candidates_[static_cast<size_t>(rng.uniform() * candidates_.size())];
  const ps::PhotometricData& d = objects_[o];
  const AugmentationDraw draw = drawAugmentation(rng, lightDirections_[o], aug);
  ps::buildPatch(d, row, col, g, draw.rotation, maps, draw.lights);
  const size_t n = g.patchFloats();
  for (size_t i = 0; i < n; ++i) maps[i] = static_cast<float>(maps[i] * draw.scale);
  const auto rn = ps::rotateAboutViewAxis(&d.normals[3 * (static_cast<size_t>(row) * d.width + col)], draw.rotation);
  normal[0] = rn[0], normal[1] = rn[1], normal[2] = rn[2];
}

}  // namespace clps::render
