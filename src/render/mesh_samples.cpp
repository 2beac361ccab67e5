#include "clps/render/mesh_samples.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>

#include "clps/render/lights.hpp"
#include "clps/render/samples.hpp"
#include "clps/runtime/error.hpp"

namespace clps::render {
namespace {

// Area-weighted points on a placed mesh.
class SurfaceSampler {
 public:
  SurfaceSampler(const TriangleMesh& mesh, const Placement& placement) : mesh_(mesh), placement_(placement) {
    double total = 0;
    for (size_t t = 0; t < mesh.triangles.size(); ++t) {
      const auto& tri = mesh.triangles[t];
      const Vec3 a = mesh.positions[tri[0]], b = mesh.positions[tri[1]], c = mesh.positions[tri[2]];
      total += 0.5 * (b - a).cross(c - a).norm();
      cumulative_.push_back(total);
    }
    area_ = total * placement.scale * placement.scale;
  }
  double area() const { return area_; }  // in pixels^2
  Vec3 point(Rng& rng) const {
    const double x = rng.uniform() * cumulative_.back();
    const size_t t = std::min(cumulative_.size() - 1,
                              static_cast<size_t>(std::upper_bound(cumulative_.begin(), cumulative_.end(), x) - cumulative_.begin()));
    double u = rng.uniform(), v = rng.uniform();
    if (u + v > 1) u = 1 - u, v = 1 - v;
    const auto& tri = mesh_.triangles[t];
    const Vec3 a = mesh_.positions[tri[0]], b = mesh_.positions[tri[1]], c = mesh_.positions[tri[2]];
    return placement_.apply(a + (b - a) * static_cast<float>(u) + (c - a) * static_cast<float>(v));
  }

 private:
  const TriangleMesh& mesh_;
  const Placement& placement_;
  std::vector<double> cumulative_;
  double area_ = 0;
};

Vec3 randomUnit(Rng& rng) {
  Vec3 v;
  do v = Vec3{static_cast<float>(rng.normal()), static_cast<float>(rng.normal()), static_cast<float>(rng.normal())};
  while (v.norm() < 1e-6f);
  return v.normalized();
}

SurfaceMaterials sampleMaterials(Rng& rng, const SurfaceSampler& where, const MeshSceneSampling& s, int siteBudget) {
  SurfaceMaterials m;
  if (rng.chance(s.uniformMaterialChance)) {
    m = SurfaceMaterials::uniform(sampleMaterial(s.family, rng, false, s.baseColour));
  } else {
    const double cell = rng.logUniform(s.minCellPixels, s.maxCellPixels);
    const int count = std::clamp(static_cast<int>(std::lround(where.area() / (cell * cell))), 2, std::max(2, siteBudget));
    for (int i = 0; i < count; ++i) {
      m.sites.push_back(where.point(rng));
      m.materials.push_back(sampleMaterial(s.family, rng, false, s.baseColour));
    }
  }
  if (rng.chance(s.patternChance)) {
    SolidPattern p;
    const double kind = rng.uniform();
    p.kind = kind < 0.4 ? SolidPattern::Kind::Speckle : kind < 0.8 ? SolidPattern::Kind::TwoTone : SolidPattern::Kind::Stripes;
    p.floor = static_cast<float>(rng.logUniform(0.1, 0.6));
    p.scale = static_cast<float>(rng.logUniform(0.7, 8));
    p.threshold = static_cast<float>(rng.uniform(0.3, 0.7));
    p.stripeDirection = randomUnit(rng);
    p.seed = rng.next();
    m.pattern = p;
  }
  return m;
}

NormalDetail sampleDetail(Rng& rng, const SurfaceSampler& where, double extent, const MeshSceneSampling& s) {
  NormalDetail d;
  if (rng.chance(s.wavesChance)) {
    const int n = rng.uniformInt(2, 4);
    for (int i = 0; i < n; ++i) {
      const double wavelength = rng.logUniform(3, std::max(6.0, 1.2 * extent));
      const double k = 2 * M_PI / wavelength, slope = rng.uniform(0.03, 0.3);
      d.waves.push_back({randomUnit(rng) * static_cast<float>(k), static_cast<float>(slope / k),
                         static_cast<float>(rng.uniform(0, 2 * M_PI))});
    }
  }
  if (rng.chance(s.bumpsChance)) {
    const int n = rng.uniformInt(1, 12);
    for (int i = 0; i < n; ++i) {
      const double sigma = rng.logUniform(1.5, std::max(2.0, 0.4 * extent));
      const double amp = sigma * rng.uniform(0.2, 1.2) * (rng.chance(0.5) ? 1 : -1);
      d.bumps.push_back({where.point(rng), static_cast<float>(sigma), static_cast<float>(amp)});
    }
  }
  if (rng.chance(s.groovesChance)) {
    const int n = rng.uniformInt(1, 3);
    for (int i = 0; i < n; ++i) {
      const Vec3 normal = randomUnit(rng), through = where.point(rng);
      const double width = rng.uniform(0.5, 2.5);
      d.grooves.push_back({normal, normal.dot(through), static_cast<float>(width), static_cast<float>(width * rng.uniform(0.5, 3))});
    }
  }
  return d;
}

// A square of half-side `half` centred at `centre` with normal `n`, as a two-triangle mesh.
std::shared_ptr<const TriangleMesh> planeMesh(const Vec3& centre, const Vec3& n, float half) {
  auto mesh = std::make_shared<TriangleMesh>();
  const Vec3 t = (std::fabs(n.x) > 0.5f ? Vec3{0, 1, 0} : Vec3{1, 0, 0}).cross(n).normalized(), b = n.cross(t);
  mesh->name = "plane";
  mesh->positions = {centre + (t + b) * -half, centre + (t - b) * half, centre + (t + b) * half, centre + (b - t) * half};
  mesh->triangles = {{0, 1, 2}, {0, 2, 3}};
  mesh->cornerNormals.assign(6, n);
  return mesh;
}

}  // namespace

MeshLibrary MeshLibrary::load(const std::vector<std::filesystem::path>& sources, const MeshPreparation& prep) {
  MeshLibrary lib;
  for (const auto& source : sources)
    for (const auto& file : meshFilesIn(source)) {
      lib.meshes.push_back(std::make_shared<TriangleMesh>(loadMesh(file, prep)));
      lib.names.push_back(file.filename().string());
    }
  if (lib.meshes.empty()) throw clps::Error("mesh scenes: no mesh files given");
  return lib;
}

MeshScene sampleMeshScene(Rng& rng, const MeshLibrary& library, const MeshSceneSampling& s) {
  if (library.meshes.empty()) throw clps::Error("mesh scenes: the mesh library is empty");
  MeshScene scene;
  scene.width = scene.height = s.gridSize;
  const double side = s.gridSize;
  const int objects = rng.uniformInt(s.minObjects, s.maxObjects);
  const bool backdrop = rng.chance(s.backdropChance), floor = !backdrop && rng.chance(s.floorChance);
  const int siteBudget = s.maxSites / (objects + (backdrop || floor ? 1 : 0));
  Vec3 firstCentre;
  double firstRadius = 0;
  for (int i = 0; i < objects; ++i) {
    MeshScene::Surface surface;
    surface.mesh = library.meshes[std::min(library.meshes.size() - 1, static_cast<size_t>(rng.uniform() * library.meshes.size()))];
    const double radius = rng.logUniform(s.minRadius, s.maxRadius) * side;
    Vec3 centre;
    if (i == 0) {
      centre = {static_cast<float>(rng.uniform(-0.25, 0.25) * side), static_cast<float>(rng.uniform(-0.25, 0.25) * side), 0};
      firstCentre = centre, firstRadius = radius;
    } else {  // beside the first, overlapping it in the view, in front of it or behind
      const double a = rng.uniform(0, 2 * M_PI), dist = rng.uniform(0.3, 0.9) * (radius + firstRadius);
      centre = firstCentre + Vec3{static_cast<float>(dist * std::cos(a)), static_cast<float>(dist * std::sin(a)),
                                  static_cast<float>(rng.uniform(-0.7, 0.7) * (radius + firstRadius))};
    }
    surface.placement = {Rotation3::uniform(rng), static_cast<float>(radius), centre};
    const SurfaceSampler where(*surface.mesh, surface.placement);
    surface.materials = sampleMaterials(rng, where, s, siteBudget);
    surface.detail = sampleDetail(rng, where, radius, s);
    scene.surfaces.push_back(std::move(surface));
  }
  if (backdrop || floor) {
    Vec3 n;
    float lowest = std::numeric_limits<float>::infinity();
    const double azimuth = rng.uniform(0, 2 * M_PI);
    const Vec3 u{static_cast<float>(std::cos(azimuth)), static_cast<float>(std::sin(azimuth)), 0};
    const double tilt = (backdrop ? rng.uniform(0, 40) : rng.uniform(50, 80)) * M_PI / 180;
    n = (Vec3{0, 0, 1} * static_cast<float>(std::cos(tilt)) + u * static_cast<float>(std::sin(tilt))).normalized();
    for (const auto& surface : scene.surfaces)
      for (const Vec3& p : surface.mesh->positions) lowest = std::min(lowest, n.dot(surface.placement.apply(p)));
    // Behind the objects (a backdrop), or under them with the objects sunk in a little (a floor).
    const double gap = backdrop ? -rng.uniform(0, 0.3) * side : rng.uniform(0, 0.15) * firstRadius;
    const float offset = lowest + static_cast<float>(gap);
    const Vec3 centre = n * offset;  // the plane's point nearest the origin
    const float half = static_cast<float>((backdrop ? 1.5 : 3.0) * side);
    MeshScene::Surface plane;
    plane.mesh = planeMesh(centre, n, half);
    const SurfaceSampler where(*plane.mesh, plane.placement);
    plane.materials = sampleMaterials(rng, where, s, siteBudget);
    plane.detail = sampleDetail(rng, where, side, s);
    scene.surfaces.push_back(std::move(plane));
  }
  return scene;
}

PooledMeshScene renderPooledScene(const MeshLibrary& library, const MeshSceneSampling& sampling, int minLights,
                                  int maxLights, double jitterDegrees, uint64_t sceneSeed) {
  const auto start = std::chrono::steady_clock::now();
  const int margin = SceneGenerator::kMargin, side = sampling.gridSize;
  PooledMeshScene pooled;
  std::unique_ptr<MeshSceneRenderer> renderer;
  for (int attempt = 0;; ++attempt) {  // a view with too little surface is drawn again
    Rng rng(hashSeed(sceneSeed, 0x3e5ce, attempt));
    renderer = std::make_unique<MeshSceneRenderer>(sampleMeshScene(rng, library, sampling));
    const MeshRender coverage = renderer->render({}, sampling.tracing, 0);  // primary rays only
    pooled.candidates.clear();
    for (int r = margin; r < side - margin; ++r)
      for (int c = margin; c < side - margin; ++c)
        if (coverage.mask[coverage.pixel(r, c)]) pooled.candidates.push_back({r, c});
    if (pooled.candidates.size() >= 16 || attempt >= 20) break;
  }
  if (pooled.candidates.empty()) pooled.candidates.push_back({side / 2, side / 2});
  Rng rng(hashSeed(sceneSeed, 0x11647));
  const int n = rng.uniformInt(minLights, maxLights);
  pooled.lights = uniformHemisphere(n, rng.uniform(0, 2 * M_PI), jitterDegrees, rng);
  PathTracing tracing = sampling.tracing;
  tracing.channels = 1;
  pooled.render = renderer->render(pooled.lights, tracing, hashSeed(sceneSeed, 0x9a7b));
  pooled.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return pooled;
}

MeshSampleSlot meshSampleSlot(int64_t meshSample, int samplesPerScene, int lanes) {
  const int64_t lane = meshSample % lanes, q = meshSample / lanes + lane * samplesPerScene / lanes;
  return {q / samplesPerScene * lanes + lane, static_cast<int>(q % samplesPerScene)};
}

int64_t lastMeshSampleOf(int64_t scene, int samplesPerScene, int lanes) {
  const int64_t lane = scene % lanes, ordinal = scene / lanes;
  const int64_t lastQ = (ordinal + 1) * samplesPerScene - 1 - lane * samplesPerScene / lanes;
  return lastQ * lanes + lane;
}

std::shared_ptr<const PooledMeshScene> MeshScenePool::fill(int64_t scene, const std::shared_ptr<Entry>& entry) {
  std::shared_ptr<const PooledMeshScene> rendered;
  std::exception_ptr error;
  try {
    rendered = render_(scene);
  } catch (...) {
    error = std::current_exception();
  }
  {
    std::lock_guard<std::mutex> lock(mutex_);
    entry->ready = true;
    entry->scene = rendered;
    entry->error = error;
  }
  ready_.notify_all();
  if (error) std::rethrow_exception(error);
  return rendered;
}

std::shared_ptr<const PooledMeshScene> MeshScenePool::get(int64_t scene) {
  std::shared_ptr<Entry> entry;
  {
    std::unique_lock<std::mutex> lock(mutex_);
    auto& e = entries_[scene];
    if (e) {
      entry = e;
      ready_.wait(lock, [&] { return entry->ready; });
      if (entry->error) std::rethrow_exception(entry->error);
      return entry->scene;
    }
    e = entry = std::make_shared<Entry>();
  }
  return fill(scene, entry);
}

void MeshScenePool::prefetch(int64_t scene) {
  std::shared_ptr<Entry> entry;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    auto& e = entries_[scene];
    if (e) return;
    e = entry = std::make_shared<Entry>();
  }
  fill(scene, entry);
}

void MeshScenePool::releaseBefore(int64_t meshSample, int samplesPerScene, int lanes) {
  std::lock_guard<std::mutex> lock(mutex_);
  for (auto it = entries_.begin(); it != entries_.end();)
    if (it->second->ready && lastMeshSampleOf(it->first, samplesPerScene, lanes) < meshSample)
      it = entries_.erase(it);
    else
      ++it;
}

size_t MeshScenePool::size() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return entries_.size();
}

}  // namespace clps::render
