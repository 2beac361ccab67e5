#include "clps/render/mesh_scene.hpp"

#include <embree3/rtcore.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <mutex>
#include <numeric>
#include <string>
#include <thread>

#include "clps/runtime/error.hpp"

namespace clps::render {
namespace {

constexpr float kPi = 3.14159265358979f;
const Vec3 kView{0, 0, 1};

// One Embree device for the process: creating one costs milliseconds and it is thread-safe.
RTCDevice embreeDevice() {
  static std::once_flag once;
  static RTCDevice device = nullptr;
  std::call_once(once, [] {
    device = rtcNewDevice("verbose=0");
    if (!device) throw clps::Error("Embree: cannot create a device (error " + std::to_string(rtcGetDeviceError(nullptr)) + ")");
  });
  return device;
}

float latticeValue(uint64_t seed, int x, int y, int z) {
  const uint64_t h = hashSeed(seed, static_cast<uint64_t>(static_cast<int64_t>(x)),
                              static_cast<uint64_t>(static_cast<int64_t>(y)), static_cast<uint64_t>(static_cast<int64_t>(z)));
  return static_cast<float>(h >> 40) * (1.0f / 16777216.0f);
}

// Trilinear value noise in [0, 1).
float valueNoise(uint64_t seed, const Vec3& p) {
  const float fx = std::floor(p.x), fy = std::floor(p.y), fz = std::floor(p.z);
  const int x = static_cast<int>(fx), y = static_cast<int>(fy), z = static_cast<int>(fz);
  const float tx = p.x - fx, ty = p.y - fy, tz = p.z - fz;
  float v = 0;
  for (int c = 0; c < 8; ++c) {
    const int dx = c & 1, dy = (c >> 1) & 1, dz = c >> 2;
    const float w = (dx ? tx : 1 - tx) * (dy ? ty : 1 - ty) * (dz ? tz : 1 - tz);
    v += w * latticeValue(seed, x + dx, y + dy, z + dz);
  }
  return v;
}

// Nearest-site lookup over a surface's Voronoi sites: a k-d tree, built once per scene.
class SiteTree {
 public:
  explicit SiteTree(const std::vector<Vec3>& sites) : sites_(sites), order_(sites.size()) {
    std::iota(order_.begin(), order_.end(), 0);
    if (!order_.empty()) build(0, order_.size(), 0);
  }
  int nearest(const Vec3& p) const {
    if (order_.empty()) return -1;
    int best = order_[0];
    float bestD = dist2(p, sites_[order_[0]]);
    search(0, order_.size(), 0, p, best, bestD);
    return best;
  }

 private:
  static float coord(const Vec3& v, int axis) { return axis == 0 ? v.x : axis == 1 ? v.y : v.z; }
  static float dist2(const Vec3& a, const Vec3& b) { return (a - b).dot(a - b); }
  void build(size_t lo, size_t hi, int axis) {
    if (hi - lo <= 1) return;
    const size_t mid = (lo + hi) / 2;
    std::nth_element(order_.begin() + lo, order_.begin() + mid, order_.begin() + hi,
                     [&](int a, int b) { return coord(sites_[a], axis) < coord(sites_[b], axis); });
    build(lo, mid, (axis + 1) % 3);
    build(mid + 1, hi, (axis + 1) % 3);
  }
  void search(size_t lo, size_t hi, int axis, const Vec3& p, int& best, float& bestD) const {
    if (hi <= lo) return;
    const size_t mid = (lo + hi) / 2;
    const Vec3& s = sites_[order_[mid]];
    const float d = dist2(p, s);
    if (d < bestD || (d == bestD && order_[mid] < best)) bestD = d, best = order_[mid];
    const float delta = coord(p, axis) - coord(s, axis);
    const int next = (axis + 1) % 3;
    if (delta < 0) {
      search(lo, mid, next, p, best, bestD);
      if (delta * delta <= bestD) search(mid + 1, hi, next, p, best, bestD);
    } else {
      search(mid + 1, hi, next, p, best, bestD);
      if (delta * delta <= bestD) search(lo, mid, next, p, best, bestD);
    }
  }
  const std::vector<Vec3>& sites_;
  std::vector<int> order_;
};

// What the renderer needs of a surface point.
struct SurfacePoint {
  Vec3 position, shading, geometric;  // both normals face the incoming ray
  PreparedMaterial material;
  std::array<float, 3> diffuseAlbedo{};
};

// Cosine-weighted direction about n.
Vec3 cosineSample(const Vec3& n, double u1, double u2) {
  const float r = static_cast<float>(std::sqrt(u1)), phi = static_cast<float>(2 * M_PI * u2);
  const Vec3 t = (std::fabs(n.x) > 0.5f ? Vec3{0, 1, 0} : Vec3{1, 0, 0}).cross(n).normalized();
  const Vec3 b = n.cross(t);
  const float z = std::sqrt(std::max(0.0f, 1 - r * r));
  return (t * (r * std::cos(phi)) + b * (r * std::sin(phi)) + n * z).normalized();
}

// A half vector drawn from GGX's D(h) (n.h), about n.
Vec3 ggxHalfSample(const Vec3& n, float alpha, double u1, double u2) {
  const double tan2 = alpha * alpha * u1 / std::max(1e-12, 1 - u1);
  const float cosT = static_cast<float>(1 / std::sqrt(1 + tan2)), sinT = std::sqrt(std::max(0.0f, 1 - cosT * cosT));
  const float phi = static_cast<float>(2 * M_PI * u2);
  const Vec3 t = (std::fabs(n.x) > 0.5f ? Vec3{0, 1, 0} : Vec3{1, 0, 0}).cross(n).normalized();
  const Vec3 b = n.cross(t);
  return (t * (sinT * std::cos(phi)) + b * (sinT * std::sin(phi)) + n * cosT).normalized();
}

float ggxD(float nDotH, float a) {
  const float a2 = a * a, t = 1 + (a2 - 1) * nDotH * nDotH;
  return a2 / (kPi * t * t);
}

// The probability of sampling the specular lobe at a vertex: metals reflect only through it,
// dielectrics mostly diffusely.
float specularLobeChance(const PreparedMaterial& m) {
  if (m.lambertian) return 0;
  return std::clamp(0.25f + 0.7f * m.metallic, 0.1f, 0.95f);
}

}  // namespace

Rotation3 Rotation3::uniform(Rng& rng) {
  double q[4], n2 = 0;
  do {
    n2 = 0;
    for (double& c : q) c = rng.normal(), n2 += c * c;
  } while (n2 < 1e-12);
  const double s = 1 / std::sqrt(n2);
  const double w = q[0] * s, x = q[1] * s, y = q[2] * s, z = q[3] * s;
  Rotation3 r;
  r.m = {static_cast<float>(1 - 2 * (y * y + z * z)), static_cast<float>(2 * (x * y - z * w)), static_cast<float>(2 * (x * z + y * w)),
         static_cast<float>(2 * (x * y + z * w)), static_cast<float>(1 - 2 * (x * x + z * z)), static_cast<float>(2 * (y * z - x * w)),
         static_cast<float>(2 * (x * z - y * w)), static_cast<float>(2 * (y * z + x * w)), static_cast<float>(1 - 2 * (x * x + y * y))};
  return r;
}

Rotation3 Rotation3::aboutAxis(const Vec3& axis, double radians) {
  const Vec3 a = axis.normalized();
  const double c = std::cos(radians), s = std::sin(radians), t = 1 - c;
  Rotation3 r;
  r.m = {static_cast<float>(t * a.x * a.x + c), static_cast<float>(t * a.x * a.y - s * a.z), static_cast<float>(t * a.x * a.z + s * a.y),
         static_cast<float>(t * a.x * a.y + s * a.z), static_cast<float>(t * a.y * a.y + c), static_cast<float>(t * a.y * a.z - s * a.x),
         static_cast<float>(t * a.x * a.z - s * a.y), static_cast<float>(t * a.y * a.z + s * a.x), static_cast<float>(t * a.z * a.z + c)};
  return r;
}

Vec3 NormalDetail::gradient(const Vec3& p) const {
  Vec3 g;
  for (const Wave& w : waves) g = g + w.k * (w.amplitude * std::cos(w.k.dot(p) + w.phase));
  for (const Bump& b : bumps) {
    const Vec3 d = p - b.centre;
    const float s2 = b.sigma * b.sigma;
    g = g + d * (-b.amplitude / s2 * std::exp(-d.dot(d) / (2 * s2)));
  }
  for (const Groove& gr : grooves) {
    const float d = gr.normal.dot(p) - gr.offset, w2 = gr.width * gr.width;
    g = g + gr.normal * (gr.depth * d / w2 * std::exp(-d * d / (2 * w2)));
  }
  return g;
}

Vec3 NormalDetail::perturb(const Vec3& p, const Vec3& n) const {
  if (empty()) return n;
  const Vec3 g = gradient(p);
  const Vec3 tangential = g - n * g.dot(n);
  return (n - tangential).normalized();
}

float SolidPattern::factor(const Vec3& p) const {
  float t = 0;
  switch (kind) {
    case Kind::Speckle: t = valueNoise(seed, p * (1 / scale)); break;
    case Kind::TwoTone: t = valueNoise(seed, p * (1 / scale)) > threshold ? 1.0f : 0.0f; break;
    case Kind::Stripes: t = std::fabs(std::sin(stripeDirection.dot(p) * kPi / scale)) > threshold ? 1.0f : 0.0f; break;
  }
  return floor + (1 - floor) * t;
}

SurfaceMaterials SurfaceMaterials::uniform(const Material& m) {
  SurfaceMaterials s;
  s.sites = {Vec3{}};
  s.materials = {m};
  return s;
}

struct MeshSceneRenderer::Impl {
  struct Surface {
    const MeshScene::Surface* source;
    std::vector<Vec3> world;        // world positions of the mesh's vertices
    Rotation3 normalRotation;       // rotation of the normals (uniform scale: the rotation itself)
    std::unique_ptr<SiteTree> sites;
    std::vector<PreparedMaterial> prepared;  // per site, without the pattern
  };
  MeshScene scene;
  std::vector<Surface> surfaces;
  RTCScene rtc = nullptr;
  float top = 0;  // z above every surface: where primary rays start

  explicit Impl(const MeshScene& described) : scene(described) {
    if (scene.width < 1 || scene.height < 1) throw clps::Error("mesh scene: the image must be at least 1 x 1 pixels");
    RTCDevice device = embreeDevice();
    rtc = rtcNewScene(device);
    surfaces.resize(scene.surfaces.size());
    top = -std::numeric_limits<float>::infinity();
    for (size_t i = 0; i < scene.surfaces.size(); ++i) {
      const MeshScene::Surface& src = scene.surfaces[i];
      if (!src.mesh || src.mesh->triangles.empty()) throw clps::Error("mesh scene: surface " + std::to_string(i) + " has no triangles");
      if (src.materials.sites.empty() || src.materials.sites.size() != src.materials.materials.size())
        throw clps::Error("mesh scene: surface " + std::to_string(i) + " needs one material per site");
      Surface& s = surfaces[i];
      s.source = &src;
      s.normalRotation = src.placement.rotation;
      s.world.reserve(src.mesh->positions.size());
      for (const Vec3& p : src.mesh->positions) {
        s.world.push_back(src.placement.apply(p));
        top = std::max(top, s.world.back().z);
      }
      s.sites = std::make_unique<SiteTree>(src.materials.sites);
      for (const Material& m : src.materials.materials) s.prepared.emplace_back(m);
      RTCGeometry g = rtcNewGeometry(device, RTC_GEOMETRY_TYPE_TRIANGLE);
      auto* vb = static_cast<float*>(rtcSetNewGeometryBuffer(g, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3,
                                                             3 * sizeof(float), s.world.size()));
      for (size_t v = 0; v < s.world.size(); ++v) vb[3 * v] = s.world[v].x, vb[3 * v + 1] = s.world[v].y, vb[3 * v + 2] = s.world[v].z;
      auto* ib = static_cast<unsigned*>(rtcSetNewGeometryBuffer(g, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3,
                                                                3 * sizeof(unsigned), src.mesh->triangles.size()));
      for (size_t t = 0; t < src.mesh->triangles.size(); ++t)
        for (int k = 0; k < 3; ++k) ib[3 * t + k] = src.mesh->triangles[t][k];
      rtcCommitGeometry(g);
      rtcAttachGeometryByID(rtc, g, static_cast<unsigned>(i));
      rtcReleaseGeometry(g);
    }
    rtcCommitScene(rtc);
    if (rtcGetDeviceError(device) != RTC_ERROR_NONE) throw clps::Error("Embree: building the scene failed");
    top += 1;
  }
  ~Impl() {
    if (rtc) rtcReleaseScene(rtc);
  }

  // The surface point of a hit, both normals turned toward `towardRay` (the direction back
  // along the ray): surfaces are two-sided, as open meshes and ground quads need.
  SurfacePoint point(const RTCRayHit& rh, const Vec3& towardRay) const {
    const Surface& s = surfaces[rh.hit.geomID];
    const TriangleMesh& mesh = *s.source->mesh;
    const auto& tri = mesh.triangles[rh.hit.primID];
    const float u = rh.hit.u, v = rh.hit.v, w = 1 - u - v;
    SurfacePoint sp;
    sp.position = s.world[tri[0]] * w + s.world[tri[1]] * u + s.world[tri[2]] * v;
    sp.geometric = Vec3{rh.hit.Ng_x, rh.hit.Ng_y, rh.hit.Ng_z}.normalized();
    const size_t c = 3 * static_cast<size_t>(rh.hit.primID);
    Vec3 n = s.normalRotation.apply(mesh.cornerNormals[c] * w + mesh.cornerNormals[c + 1] * u + mesh.cornerNormals[c + 2] * v).normalized();
    if (sp.geometric.dot(towardRay) < 0) sp.geometric = sp.geometric * -1;
    if (n.dot(sp.geometric) < 0) n = n * -1;
    n = s.source->detail.perturb(sp.position, n);
    // A shading normal facing away from the ray (interpolated normals near an outline, strong
    // detail) is bent back to graze it, so every visible point has a normal toward the viewer.
    constexpr float kMinFacing = 0.02f;
    const float facing = n.dot(towardRay);
    if (facing < kMinFacing) n = (n + towardRay * (kMinFacing - facing)).normalized();
    sp.shading = n;
    const int site = s.sites->nearest(sp.position);
    const SurfaceMaterials& mats = s.source->materials;
    if (mats.pattern) {
      Material m = mats.materials[site];
      const float f = mats.pattern->factor(sp.position);
      for (float& b : m.baseColor) b *= f;
      sp.material = PreparedMaterial(m);
      sp.diffuseAlbedo = m.diffuseAlbedo();
    } else {
      sp.material = s.prepared[site];
      sp.diffuseAlbedo = mats.materials[site].diffuseAlbedo();
    }
    return sp;
  }

  bool intersect(const Vec3& origin, const Vec3& dir, RTCRayHit& rh, int64_t& rays) const {
    RTCIntersectContext ctx;
    rtcInitIntersectContext(&ctx);
    rh.ray.org_x = origin.x, rh.ray.org_y = origin.y, rh.ray.org_z = origin.z;
    rh.ray.dir_x = dir.x, rh.ray.dir_y = dir.y, rh.ray.dir_z = dir.z;
    rh.ray.tnear = 0, rh.ray.tfar = std::numeric_limits<float>::infinity();
    rh.ray.mask = 0xffffffffu, rh.ray.flags = 0, rh.ray.time = 0, rh.ray.id = 0;
    rh.hit.geomID = RTC_INVALID_GEOMETRY_ID, rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
    rtcIntersect1(rtc, &ctx, &rh);
    ++rays;
    return rh.hit.geomID != RTC_INVALID_GEOMETRY_ID;
  }

  bool occluded(const Vec3& origin, const Vec3& dir, int64_t& rays) const {
    RTCIntersectContext ctx;
    rtcInitIntersectContext(&ctx);
    RTCRay r;
    r.org_x = origin.x, r.org_y = origin.y, r.org_z = origin.z;
    r.dir_x = dir.x, r.dir_y = dir.y, r.dir_z = dir.z;
    r.tnear = 0, r.tfar = std::numeric_limits<float>::infinity();
    r.mask = 0xffffffffu, r.flags = 0, r.time = 0, r.id = 0;
    rtcOccluded1(rtc, &ctx, &r);
    ++rays;
    return r.tfar < 0;
  }

  // Origin of a ray leaving a surface point to the side of its geometric normal.
  static Vec3 offset(const SurfacePoint& sp) {
    const float eps = 1e-3f * (1 + std::max({std::fabs(sp.position.x), std::fabs(sp.position.y), std::fabs(sp.position.z)}) / 64);
    return sp.position + sp.geometric * eps;
  }

  // Adds weight * pi f(l, wo) max(0, n.l) V(l) for every light to out[L][channels].
  void gather(const SurfacePoint& sp, const Vec3& wo, const std::array<float, 3>& weight, const std::vector<Vec3>& lights,
              const PathTracing& opt, float* out, int64_t& rays) const {
    const Vec3 origin = offset(sp);
    float f[3];
    for (size_t j = 0; j < lights.size(); ++j) {
      const Vec3& l = lights[j];
      const float cosL = sp.shading.dot(l);
      if (cosL <= 0 || sp.geometric.dot(l) <= 0) continue;  // attached shadow, or the light behind the facet
      evaluateBrdf(sp.material, sp.shading, l, wo, opt.channels, f);
      if (f[0] <= 0 && (opt.channels == 1 || (f[1] <= 0 && f[2] <= 0))) continue;
      if (opt.shadows && occluded(origin, l, rays)) continue;
      for (int ch = 0; ch < opt.channels; ++ch) out[j * opt.channels + ch] += weight[ch] * kPi * f[ch] * cosL;
    }
  }

  // Indirect light of one path from surface point `sp` seen along -wo: `bounces` vertices, each
  // lit by every light (next-event estimation), weights the path's throughput.
  void tracePath(SurfacePoint sp, Vec3 wo, float share, Rng& rng, const std::vector<Vec3>& lights, const PathTracing& opt,
                 float* out, int64_t& rays) const {
    std::array<float, 3> beta{share, share, share};
    float f[3];
    for (int bounce = 0; bounce < opt.bounces; ++bounce) {
      const PreparedMaterial& m = sp.material;
      const float ps = specularLobeChance(m);
      const double u0 = rng.uniform(), u1 = rng.uniform(), u2 = rng.uniform();
      Vec3 wi;
      if (u0 < ps) {
        const Vec3 h = ggxHalfSample(sp.shading, m.alpha, u1, u2);
        wi = (h * (2 * wo.dot(h)) - wo).normalized();
      } else {
        wi = cosineSample(sp.shading, u1, u2);
      }
      const float cosI = sp.shading.dot(wi);
      if (cosI <= 0 || sp.geometric.dot(wi) <= 0) return;
      // The mixture's density of wi: both lobes can produce it.
      float pdf = (1 - ps) * cosI / kPi;
      if (ps > 0) {
        const Vec3 h = (wi + wo).normalized();
        const float nh = std::max(0.0f, sp.shading.dot(h)), oh = std::fabs(wo.dot(h));
        pdf += ps * ggxD(nh, m.alpha) * nh / std::max(4 * oh, 1e-8f);
      }
      if (!(pdf > 1e-12f)) return;
      evaluateBrdf(m, sp.shading, wi, wo, opt.channels, f);
      for (int ch = 0; ch < opt.channels; ++ch) beta[ch] *= f[ch] * cosI / pdf;
      if (opt.channels == 1) beta[1] = beta[2] = beta[0];
      const float strongest = std::max({beta[0], beta[1], beta[2]});
      if (!(strongest > 0)) return;
      // Russian roulette once the path carries little: unbiased, and most paths end early.
      if (strongest < 0.05f * share) {
        const float keep = strongest / (0.05f * share);
        if (rng.uniform() >= keep) return;
        for (float& b : beta) b /= keep;
      }
      RTCRayHit rh;
      if (!intersect(offset(sp), wi, rh, rays)) return;  // nothing beyond the scene emits
      sp = point(rh, wi * -1);
      wo = wi * -1;
      gather(sp, wo, beta, lights, opt, out, rays);
    }
  }
};

MeshSceneRenderer::MeshSceneRenderer(const MeshScene& scene) : impl_(std::make_unique<Impl>(scene)) {}
MeshSceneRenderer::~MeshSceneRenderer() = default;

MeshRender MeshSceneRenderer::render(const std::vector<Vec3>& lights, const PathTracing& opt, uint64_t seed) const {
  if (opt.channels != 1 && opt.channels != 3) throw clps::Error("mesh scene: channels must be 1 or 3");
  if (opt.bounces < 0 || opt.pathsPerPixel < 0) throw clps::Error("mesh scene: bounces and paths per pixel must be >= 0");
  const Impl& s = *impl_;
  const int W = s.scene.width, H = s.scene.height, L = static_cast<int>(lights.size()), C = opt.channels;
  MeshRender out;
  out.width = W, out.height = H, out.lights = L, out.channels = C;
  const size_t pixels = static_cast<size_t>(W) * H;
  out.values.assign(pixels * L * C, 0.0f);
  out.mask.assign(pixels, 0);
  out.normals.assign(pixels, Vec3{0, 0, 0});
  out.depth.assign(pixels, 0.0f);
  out.diffuseAlbedo.assign(pixels, {0, 0, 0});
  auto worldX = [&](double col) { return static_cast<float>(col - (W - 1) / 2.0); };
  auto worldY = [&](double row) { return static_cast<float>((H - 1) / 2.0 - row); };
  const Vec3 down{0, 0, -1};

  const int threads = opt.threads > 0 ? opt.threads : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  std::vector<int64_t> rays(static_cast<size_t>(threads), 0);
  // Rows r = t, t + threads, ... on thread t: each pixel's result is its own, so any split gives
  // the same bytes.
  auto onRows = [&](const std::function<void(int row, int64_t& rays)>& rowTask) {
    std::vector<std::thread> pool;
    std::vector<std::exception_ptr> errors(static_cast<size_t>(threads));
    auto run = [&](int t) {
      try {
        for (int r = t; r < H; r += threads) rowTask(r, rays[static_cast<size_t>(t)]);
      } catch (...) {
        errors[static_cast<size_t>(t)] = std::current_exception();
      }
    };
    for (int t = 1; t < threads; ++t) pool.emplace_back(run, t);
    run(0);
    for (auto& th : pool) th.join();
    for (auto& e : errors)
      if (e) std::rethrow_exception(e);
  };

  // Pass 1: the pixel centres.
  std::vector<int> centreGeom(pixels, -1);
  onRows([&](int r, int64_t& rayCount) {
    for (int c = 0; c < W; ++c) {
      RTCRayHit rh;
      if (!s.intersect({worldX(c), worldY(r), s.top}, down, rh, rayCount)) continue;
      const SurfacePoint sp = s.point(rh, kView);
      const size_t p = out.pixel(r, c);
      out.mask[p] = 1;
      out.normals[p] = sp.shading;
      out.depth[p] = sp.position.z;
      centreGeom[p] = static_cast<int>(rh.hit.geomID);
    }
  });
  // An edge pixel: a 4-neighbour differs in coverage or surface, its normal is more than ~25
  // degrees away, or its depth more than 1.5 px: partial coverage and mixed normals there.
  auto isEdge = [&](int r, int c) {
    const size_t p = out.pixel(r, c);
    const int dr[4] = {-1, 1, 0, 0}, dc[4] = {0, 0, -1, 1};
    for (int k = 0; k < 4; ++k) {
      const int rr = r + dr[k], cc = c + dc[k];
      if (rr < 0 || cc < 0 || rr >= H || cc >= W) continue;
      const size_t q = out.pixel(rr, cc);
      if (out.mask[p] != out.mask[q]) return true;
      if (!out.mask[p]) continue;
      if (centreGeom[p] != centreGeom[q] || out.normals[p].dot(out.normals[q]) < 0.906f ||
          std::fabs(out.depth[p] - out.depth[q]) > 1.5f)
        return true;
    }
    return false;
  };

  // With a filter radius the indirect light goes to its own buffer, filtered after pass 2.
  const bool filtering = opt.indirectFilterRadius > 0 && opt.bounces > 0 && opt.pathsPerPixel > 0;
  std::vector<float> indirect(filtering ? out.values.size() : 0, 0.0f);
  std::vector<uint8_t> rendered(pixels, 0);

  // Pass 2: every pixel's samples, their direct light and their paths, for all lights at once.
  onRows([&](int r, int64_t& rayCount) {
    std::vector<float> acc(static_cast<size_t>(L) * C);
    for (int c = 0; c < W; ++c) {
      const size_t p = out.pixel(r, c);
      Rng rng(hashSeed(seed, 0x9a7b5, p));
      const bool edge = opt.edgeSamples && isEdge(r, c);
      if (!edge && !out.mask[p]) continue;
      rendered[p] = 1;
      struct Sample { bool hit; SurfacePoint sp; };
      std::vector<Sample> samples;
      const float offs[4][2] = {{-0.25f, -0.25f}, {-0.25f, 0.25f}, {0.25f, -0.25f}, {0.25f, 0.25f}};
      for (int k = 0; k < (edge ? 4 : 1); ++k) {
        const double rr = r + (edge ? offs[k][0] : 0), cc = c + (edge ? offs[k][1] : 0);
        RTCRayHit rh;
        Sample smp{false, {}};
        if (s.intersect({worldX(cc), worldY(rr), s.top}, down, rh, rayCount)) smp = {true, s.point(rh, kView)};
        samples.push_back(smp);
      }
      const float perSample = 1.0f / static_cast<float>(samples.size());
      std::fill(acc.begin(), acc.end(), 0.0f);
      std::array<float, 3> albedo{0, 0, 0};
      for (const Sample& smp : samples) {
        if (!smp.hit) continue;  // an uncovered sub-sample sees the black background
        s.gather(smp.sp, kView, {perSample, perSample, perSample}, lights, opt, acc.data(), rayCount);
        for (int ch = 0; ch < 3; ++ch) albedo[ch] += perSample * smp.sp.diffuseAlbedo[ch];
      }
      std::copy(acc.begin(), acc.end(), out.values.begin() + static_cast<std::ptrdiff_t>(p * L * C));
      // The paths start at a sub-sample drawn at random (uncovered ones carry nothing), so the
      // indirect light is the mean over the pixel's area like the direct.
      float* ind = filtering ? indirect.data() + p * L * C : out.values.data() + p * L * C;
      for (int k = 0; k < opt.pathsPerPixel && opt.bounces > 0; ++k) {
        const Sample& smp = samples[std::min(samples.size() - 1, static_cast<size_t>(rng.uniform() * samples.size()))];
        if (!smp.hit) continue;
        s.tracePath(smp.sp, kView, 1.0f / static_cast<float>(opt.pathsPerPixel), rng, lights, opt, ind, rayCount);
      }
      out.diffuseAlbedo[p] = albedo;
    }
  });
  for (int64_t n : rays) out.rays += n;
  if (filtering) {
    // The indirect light varies slowly over a surface: averaged over the pixels of the window
    // that lie on the same surface with a similar normal, near its tangent plane (an edge-aware box filter),
    // its per-pixel noise falls by about the number of such pixels, while contacts, creases and
    // depth jumps keep their own values.
    const int radius = opt.indirectFilterRadius;
    onRows([&](int r, int64_t&) {
      std::vector<double> sum(static_cast<size_t>(L) * C);
      for (int c = 0; c < W; ++c) {
        const size_t p = out.pixel(r, c);
        if (!rendered[p]) continue;
        std::fill(sum.begin(), sum.end(), 0.0);
        int count = 0;
        for (int rr = std::max(0, r - radius); rr <= std::min(H - 1, r + radius); ++rr)
          for (int cc = std::max(0, c - radius); cc <= std::min(W - 1, c + radius); ++cc) {
            const size_t q = out.pixel(rr, cc);
            if (!rendered[q]) continue;
            if (q != p) {
              if (!out.mask[p] || !out.mask[q] || centreGeom[p] != centreGeom[q]) continue;
              if (out.normals[p].dot(out.normals[q]) < 0.95f) continue;
              // q's distance from p's tangent plane: a depth jump, not the slope of the surface
              const Vec3 d{static_cast<float>(cc - c), static_cast<float>(r - rr), out.depth[q] - out.depth[p]};
              if (std::fabs(d.dot(out.normals[p])) > 0.75f) continue;
            }
            const float* iq = indirect.data() + q * L * C;
            for (size_t k = 0; k < sum.size(); ++k) sum[k] += iq[k];
            ++count;
          }
        float* v = out.values.data() + p * L * C;
        for (size_t k = 0; k < sum.size(); ++k) v[k] += static_cast<float>(sum[k] / count);
      }
    });
  }
  return out;
}

}  // namespace clps::render
