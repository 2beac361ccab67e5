// The mesh-scene renderer (mesh_scene.hpp) against Blender's Cycles, an independent path tracer:
// the same meshes (written with writePly, read by tests/render/cycles/render_with_cycles.py), the
// same placements, camera, suns and bounce count, and the images compared pixel by pixel.
// Skipped where `blender` is not on PATH (scripts/bootstrap.sh --test installs it); the glossy case
// also with Blender 4 or later, whose Principled BSDF is another model.
//
// How the two are made to solve the same equation (the script says more):
//  - Cycles samples every pixel at its centre (a Gaussian filter 0.01 px wide; its box filter is
//    always 1 px wide), as ours does; ours sub-samples edge pixels, which are left out here;
//  - a sun of strength pi W/m^2 and angle 0 is our unit directional light;
//  - Cycles' "max bounces" B counts the indirect vertices after the primary hit, each with next-
//    event estimation, as PathTracing::bounces does (checked on two facing planes: B = 0 and 1
//    give a, B = 2 and 3 give a (1 + a a'), B = 4 adds (a a')^2); B = 0 is direct light only;
//  - no clamping, no light threshold, no glossy filter, no Russian roulette in Cycles, no shadow
//    terminator offsets; the PLY's per-corner normals as custom split normals, interpolated.
#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <map>
#include <nlohmann/json.hpp>
#include <sstream>

#include "clps/render/mesh.hpp"
#include "clps/render/mesh_scene.hpp"
#include "support/files.hpp"
#include "support/meshes.hpp"
#include "support/run_tool.hpp"

using namespace clps::render;
namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

namespace {

double secondsSince(Clock::time_point t) {
  return std::chrono::duration<double>(Clock::now() - t).count();
}

// Blender's major version (0: not on PATH).
int blenderMajorVersion() {
  static const int major = [] {
    const auto r = clps::testing::runCommand("blender --version");
    const size_t at = r.out.find("Blender ");
    return r.exitCode == 0 && at != std::string::npos ? std::atoi(r.out.c_str() + at + 8) : 0;
  }();
  return major;
}

Vec3 fromAngles(double elevationDeg, double azimuthDeg) {
  const double e = elevationDeg * M_PI / 180, a = azimuthDeg * M_PI / 180;
  return Vec3{static_cast<float>(std::cos(e) * std::cos(a)), static_cast<float>(std::cos(e) * std::sin(a)),
              static_cast<float>(std::sin(e))};
}

// Elevations from steep to grazing: long cast shadows, light into and across the concavities.
std::vector<Vec3> testLights() {
  return {fromAngles(75, 20), fromAngles(55, 110), fromAngles(40, 200), fromAngles(30, 290), fromAngles(25, 45)};
}

// A unit icosphere (subdivided `levels` times) with six Gaussian dents of depth 0.28 and angular
// width 0.28 rad: pits with walls of about 45 degrees, where light inter-reflects and casts
// shadows inside the object.
TriangleMesh dentedSphere(int levels) {
  TriangleMesh m = clps::testing::icosphere(levels);
  m.name = "dented-sphere";
  const std::vector<Vec3> dents = {Vec3{0.3f, 0.2f, 0.93f}.normalized(), Vec3{-0.7f, 0.4f, 0.6f}.normalized(),
                                   Vec3{0.8f, -0.3f, 0.5f}.normalized(), Vec3{-0.2f, -0.8f, 0.55f}.normalized(),
                                   Vec3{0.1f, 0.9f, 0.4f}.normalized(),  Vec3{-0.9f, -0.3f, -0.2f}.normalized()};
  for (Vec3& p : m.positions) {
    float r = 1;
    for (const Vec3& d : dents) r -= 0.28f * std::exp(-(p - d).dot(p - d) / (2 * 0.28f * 0.28f));
    p = p * r;
  }
  prepareMesh(m, {}, m.name);
  return m;
}

// A torus around z, major radius 1, minor 0.4: lying on the ground its hole and inner ring are
// concave.
TriangleMesh torus(int around, int tube) {
  TriangleMesh m;
  m.name = "torus";
  for (int i = 0; i < around; ++i)
    for (int j = 0; j < tube; ++j) {
      const double u = 2 * M_PI * i / around, v = 2 * M_PI * j / tube;
      m.positions.push_back({float((1 + 0.4 * std::cos(v)) * std::cos(u)), float((1 + 0.4 * std::cos(v)) * std::sin(u)),
                             float(0.4 * std::sin(v))});
    }
  auto at = [&](int i, int j) { return static_cast<uint32_t>((i % around) * tube + (j % tube)); };
  for (int i = 0; i < around; ++i)
    for (int j = 0; j < tube; ++j) {
      m.triangles.push_back({at(i, j), at(i + 1, j), at(i + 1, j + 1)});
      m.triangles.push_back({at(i, j), at(i + 1, j + 1), at(i, j + 1)});
    }
  prepareMesh(m, {}, m.name);
  return m;
}

TriangleMesh groundQuad() {
  TriangleMesh m;
  m.name = "ground";
  m.positions = {{-1, -1, 0}, {1, -1, 0}, {1, 1, 0}, {-1, 1, 0}};
  m.triangles = {{0, 1, 2}, {0, 2, 3}};
  prepareMesh(m, {}, m.name);
  return m;
}

Material lambertian(float albedo) {
  Material m;
  m.baseColor = {albedo, albedo, albedo};
  m.lambertian = true;
  return m;
}

// 96 x 80 px (W > H: Cycles' orthographic scale is the larger side): a dented sphere of radius 24
// sunk a third into a ground quad that fills the view, and a tilted torus half sunk beside it;
// the sphere turned so that its dents face the camera and the lights at various angles.
MeshScene testScene(const Material& sphere, const Material& ring, const Material& ground) {
  MeshScene s;
  s.width = 96, s.height = 80;
  MeshScene::Surface a;
  a.mesh = std::make_shared<TriangleMesh>(dentedSphere(5));
  a.placement.rotation = Rotation3::aboutAxis({0.3f, 1, 0.2f}, 0.35);
  a.placement.scale = 24;
  a.placement.offset = {-20, 6, 8};
  a.materials = SurfaceMaterials::uniform(sphere);
  MeshScene::Surface b;
  b.mesh = std::make_shared<TriangleMesh>(torus(96, 32));
  b.placement.rotation = Rotation3::aboutAxis({1, 0.2f, 0}, 0.3);
  b.placement.scale = 14;
  b.placement.offset = {27, -12, 2};
  b.materials = SurfaceMaterials::uniform(ring);
  MeshScene::Surface g;
  g.mesh = std::make_shared<TriangleMesh>(groundQuad());
  g.placement.scale = 400;
  g.materials = SurfaceMaterials::uniform(ground);
  s.surfaces = {a, b, g};
  return s;
}

nlohmann::json materialJson(const Material& m) {
  const std::vector<float> base(m.baseColor.begin(), m.baseColor.end());
  if (m.lambertian) return {{"type", "lambertian"}, {"base", base}};
  return {{"type", "principled"},
          {"base", base},
          {"metallic", m.metallic},
          {"specular", m.specular},
          {"specular_tint", m.specularTint},
          {"roughness", m.roughness},
          {"sheen", m.sheen},
          {"sheen_tint", m.sheenTint},
          {"clearcoat", m.clearcoat},
          {"clearcoat_roughness", 1 - m.clearcoatGloss}};
}

// Cycles' images of `scene`: values [bounces][light][row][col] and its shading normals [row][col][3].
struct CyclesImages {
  int width = 0, height = 0, lights = 0;
  std::vector<float> values, normals;
  double seconds = 0;
  float at(size_t bounceSet, int light, int r, int c) const {
    return values[((bounceSet * lights + light) * height + r) * width + c];
  }
  Vec3 normal(int r, int c) const {
    const size_t i = 3 * (static_cast<size_t>(r) * width + c);
    return {normals[i], normals[i + 1], normals[i + 2]};
  }
};

CyclesImages renderWithCycles(const MeshScene& scene, const std::vector<Vec3>& lights, const std::vector<int>& bounces,
                              const std::vector<int>& samples, const fs::path& dir) {
  nlohmann::json job;
  job["width"] = scene.width, job["height"] = scene.height, job["samples"] = samples, job["seed"] = 7;
  job["threads"] = 0, job["bounces"] = bounces, job["output"] = (dir / "cycles").string();
  for (const Vec3& l : lights) job["lights"].push_back({l.x, l.y, l.z});
  for (size_t i = 0; i < scene.surfaces.size(); ++i) {
    const MeshScene::Surface& s = scene.surfaces[i];
    const fs::path ply = dir / ("surface" + std::to_string(i) + ".ply");
    writePly(*s.mesh, ply);
    // world = R (scale p) + offset, as a row-major 4 x 4
    const auto& r = s.placement.rotation.m;
    const float k = s.placement.scale;
    const Vec3& o = s.placement.offset;
    job["objects"].push_back({{"ply", ply.string()},
                              {"matrix",
                               {k * r[0], k * r[1], k * r[2], o.x, k * r[3], k * r[4], k * r[5], o.y, k * r[6],
                                k * r[7], k * r[8], o.z, 0, 0, 0, 1}},
                              {"material", materialJson(s.materials.materials.at(0))}});
  }
  std::ofstream(dir / "job.json") << job.dump(1);
  const auto start = Clock::now();
  const auto run = clps::testing::runCommand("blender -b --factory-startup --python '" CLPS_SOURCE_DIR
                                             "/tests/render/cycles/render_with_cycles.py' -- '" +
                                             (dir / "job.json").string() + "'");
  CyclesImages out;
  out.seconds = secondsSince(start);
  std::vector<size_t> shape, normalShape;
  if (run.exitCode == 0) {
    out.values = clps::testing::readNpyF32(dir / "cycles" / "cycles.npy", shape);
    out.normals = clps::testing::readNpyF32(dir / "cycles" / "normals.npy", normalShape);
  }
  const std::vector<size_t> expected = {bounces.size(), lights.size(), size_t(scene.height), size_t(scene.width)};
  EXPECT_EQ(shape, expected) << "Blender's run (exit " << run.exitCode << "):\n"
                             << run.output.substr(run.output.size() > 6000 ? run.output.size() - 6000 : 0);
  if (shape != expected || normalShape.size() != 3) return {};
  out.width = scene.width, out.height = scene.height, out.lights = static_cast<int>(lights.size());
  return out;
}

// Pixels away from outlines and creases: the pixel and its 8 neighbours covered, their normals
// within ~25 degrees and depths within 1.5 px of the pixel's (ours sub-samples the edge pixels,
// Cycles does not). `agreeing`: of those, the ones Cycles covers too with a normal within 2
// degrees of ours.
struct Interior {
  std::vector<uint8_t> geometric, agreeing;
  size_t geometricCount = 0, agreeingCount = 0;
};
Interior interiorPixels(const MeshRender& ours, const CyclesImages& cycles) {
  const int W = ours.width, H = ours.height;
  Interior in;
  in.geometric.assign(static_cast<size_t>(W) * H, 0);
  in.agreeing = in.geometric;
  for (int r = 1; r + 1 < H; ++r)
    for (int c = 1; c + 1 < W; ++c) {
      const size_t p = ours.pixel(r, c);
      bool ok = ours.mask[p];
      for (int dr = -1; dr <= 1 && ok; ++dr)
        for (int dc = -1; dc <= 1 && ok; ++dc) {
          const size_t q = ours.pixel(r + dr, c + dc);
          ok = ours.mask[q] && ours.normals[p].dot(ours.normals[q]) > 0.906f &&
               std::fabs(ours.depth[p] - ours.depth[q]) < 1.5f;
        }
      in.geometric[p] = ok;
      in.agreeing[p] = ok && cycles.normal(r, c).norm() > 0.5f &&
                       ours.normals[p].dot(cycles.normal(r, c).normalized()) > std::cos(2 * M_PI / 180);
      in.geometricCount += in.geometric[p], in.agreeingCount += in.agreeing[p];
    }
  return in;
}

// Our images beside Cycles' (cycles/cycles.npy) for a look when a figure is off: [k][L][H][W].
void writeOurs(const fs::path& file, const std::vector<const MeshRender*>& renders) {
  const MeshRender& a = *renders.front();
  std::vector<float> v;
  for (const MeshRender* m : renders)
    for (int l = 0; l < a.lights; ++l)
      for (int r = 0; r < a.height; ++r)
        for (int c = 0; c < a.width; ++c) v.push_back(m->value(r, c, l));
  clps::testing::writeNpyF32(file, {renders.size(), size_t(a.lights), size_t(a.height), size_t(a.width)}, v);
}

std::string pct(double v) {
  std::ostringstream s;
  s << std::fixed << std::setprecision(2) << 100 * v << " %";
  return s.str();
}

struct Difference {
  double meanAbs = 0, meanSigned = 0, mean = 0;  // mean |a - b|, mean (a - b), mean (a + b) / 2
  size_t pixels = 0;
  double relAbs() const { return mean > 0 ? meanAbs / mean : 0; }
  double relSigned() const { return mean > 0 ? meanSigned / mean : 0; }
};

template <class A, class B, class Keep>
Difference compare(int W, int H, int L, A a, B b, Keep keep) {
  Difference d;
  for (int l = 0; l < L; ++l)
    for (int r = 0; r < H; ++r)
      for (int c = 0; c < W; ++c) {
        if (!keep(l, r, c)) continue;
        const double x = a(l, r, c), y = b(l, r, c);
        d.meanAbs += std::fabs(x - y), d.meanSigned += x - y, d.mean += (x + y) / 2, ++d.pixels;
      }
  if (d.pixels) d.meanAbs /= d.pixels, d.meanSigned /= d.pixels, d.mean /= d.pixels;
  return d;
}

// Blender 3.4 Cycles' Principled BSDF (v1) as its kernel evaluates it, grey, for the parameters
// the script sets (no subsurface, sheen, clearcoat, transmission, anisotropy; single-scattering
// GGX): Burley's diffuse (fd90 = 0.5 + 2 r (l.h)^2, not renormalised, not coupled to the specular
// layer) times (1 - metallic); GGX with alpha = r^2 and separable Smith G with the same alpha;
// Fresnel: the dielectric Fresnel of ior = 2 / (1 - sqrt(0.08 specular)) - 1, normalised to
// blend from cspec0 = mix(0.08 specular, base, metallic) at normal incidence to 1 at grazing.
float cyclesPrincipledV1(const Material& m, const Vec3& n, const Vec3& l, const Vec3& v) {
  const float nl = n.dot(l), nv = n.dot(v);
  if (nl <= 0 || nv <= 0) return 0;
  const float base = m.baseColor[0], r = m.roughness, alpha2 = r * r * r * r;
  const Vec3 h = (l + v).normalized();
  const float lh = l.dot(h), nh = n.dot(h);
  const float fl = std::pow(1 - nl, 5.0f), fv = std::pow(1 - nv, 5.0f), rr = 2 * r * lh * lh;
  const float diffuse = base / float(M_PI) * ((1 - 0.5f * fl) * (1 - 0.5f * fv) + rr * (fl + fv + fl * fv * (rr - 1)));
  auto dielectric = [](float cosi, float eta) {
    const float c = std::fabs(cosi);
    float g = eta * eta - 1 + c * c;
    if (g <= 0) return 1.0f;
    g = std::sqrt(g);
    const float a = (g - c) / (g + c), b = (c * (g + c) - 1) / (c * (g - c) + 1);
    return 0.5f * a * a * (1 + b * b);
  };
  const float ior = 2 / (1 - std::sqrt(0.08f * m.specular)) - 1, f0 = dielectric(1, ior);
  const float fh = (dielectric(lh, ior) - f0) / (1 - f0);
  const float cspec0 = 0.08f * m.specular * (1 - m.metallic) + base * m.metallic;
  const float fresnel = cspec0 * (1 - fh) + fh;
  const float nh2 = nh * nh, tan2 = (1 - nh2) / nh2;
  const float d = alpha2 / (float(M_PI) * nh2 * nh2 * (alpha2 + tan2) * (alpha2 + tan2));
  auto g1 = [&](float c) { return 2 / (1 + std::sqrt(1 + alpha2 * (1 - c * c) / (c * c))); };
  return (1 - m.metallic) * diffuse + fresnel * d * g1(nl) * g1(nv) / (4 * nl * nv);
}

// Ours at two bounces (two seeds, for the noise) and direct only, Cycles likewise, and the
// interior pixels; `ok` false when Cycles failed or the geometry disagrees (already reported).
struct BothRenders {
  MeshRender ours, oursDirect, oursSeed2;
  CyclesImages cycles;  // bounce sets: 0 two bounces, 1 direct only
  Interior interior;
  std::vector<double> normalAngles;  // degrees between the renderers' normals, interior, sorted
  double oursSeconds = 0;
  bool ok = false;
  float oursAt(int l, int r, int c) const { return ours.value(r, c, l); }
  float directAt(int l, int r, int c) const { return oursDirect.value(r, c, l); }
  float seed2At(int l, int r, int c) const { return oursSeed2.value(r, c, l); }
  float cyclesAt(int l, int r, int c) const { return cycles.at(0, l, r, c); }
  float cyclesDirectAt(int l, int r, int c) const { return cycles.at(1, l, r, c); }
  bool inside(int r, int c) const { return interior.agreeing[ours.pixel(r, c)] != 0; }
};

constexpr int kOurPaths = 256, kCyclesSamples = 512, kBounces = 2;

BothRenders renderBoth(const MeshScene& scene, const std::vector<Vec3>& lights, const fs::path& dir) {
  BothRenders b;
  const MeshSceneRenderer renderer(scene);
  PathTracing pt;
  pt.bounces = kBounces, pt.pathsPerPixel = kOurPaths;
  const auto t0 = Clock::now();
  b.ours = renderer.render(lights, pt, 1);
  b.oursSeconds = secondsSince(t0);
  b.oursSeed2 = renderer.render(lights, pt, 2);
  PathTracing direct = pt;
  direct.bounces = 0, direct.pathsPerPixel = 0;
  b.oursDirect = renderer.render(lights, direct, 1);
  // Direct light at a pixel centre has no noise in either renderer: a few samples do.
  b.cycles = renderWithCycles(scene, lights, {kBounces, 0}, {kCyclesSamples, 4}, dir);
  if (b.cycles.values.empty()) return b;
  writeOurs(dir / "ours.npy", {&b.ours, &b.oursDirect, &b.oursSeed2});
  b.interior = interiorPixels(b.ours, b.cycles);
  EXPECT_GE(b.interior.agreeingCount, b.interior.geometricCount * 99 / 100)
      << "Cycles' coverage or normals differ from ours: the camera, the placements or the PLY disagree";
  EXPECT_GT(b.interior.agreeingCount, size_t(scene.width) * scene.height / 2);
  for (size_t p = 0; p < b.interior.agreeing.size(); ++p)
    if (b.interior.agreeing[p]) {
      const Vec3 n = b.cycles.normal(int(p) / scene.width, int(p) % scene.width).normalized();
      b.normalAngles.push_back(std::acos(std::clamp<double>(b.ours.normals[p].dot(n), -1, 1)) * 180 / M_PI);
    }
  std::sort(b.normalAngles.begin(), b.normalAngles.end());
  // Cycles stores custom normals in 16-bit per-corner frames: hundredths of a degree.
  EXPECT_LT(b.normalAngles[b.normalAngles.size() * 99 / 100], 0.5)
      << "degrees: Cycles reads other normals from the PLY";
  b.ok = !::testing::Test::HasFailure();
  return b;
}

}  // namespace

// Lambertian surfaces at two bounces: the whole image, the inter-reflected part on its own and
// the cast shadows (96 x 80 px, 5 lights; ours 256 paths per pixel, Cycles 512 samples). Measured
// when written: whole image 1.06 % mean |difference|, which is noise (ours' own 1.0 % per image,
// Cycles' 0.4 %); direct light 0.01 %; the inter-reflected part 0.9 % brighter in ours on average,
// within its noise (ours' two seeds' means differ by 0.9 %: the paths are shared by the lights,
// so their noise does not average out over them); cast shadows the same on every pixel.
TEST(Cycles, LambertianMeshesOnAGroundAgree) {
  if (blenderMajorVersion() == 0) GTEST_SKIP() << "blender is not on PATH (scripts/bootstrap.sh --test installs it)";
  const fs::path dir = clps::testing::freshTempDir("cycles-lambertian");
  const MeshScene scene = testScene(lambertian(0.8f), lambertian(0.8f), lambertian(0.7f));
  const std::vector<Vec3> lights = testLights();
  const int L = static_cast<int>(lights.size()), W = scene.width, H = scene.height;
  const BothRenders b = renderBoth(scene, lights, dir);
  ASSERT_TRUE(b.ok);
  using B = const BothRenders&;

  auto lit = [&](int l, int r, int c) {
    return b.inside(r, c) && b.oursAt(l, r, c) > 0.02f && b.cyclesAt(l, r, c) > 0.02f;
  };
  const Difference whole = compare(
      W, H, L, [&](int l, int r, int c) { return b.oursAt(l, r, c); },
      [&](int l, int r, int c) { return b.cyclesAt(l, r, c); }, lit);
  const Difference noise = compare(
      W, H, L, [&](int l, int r, int c) { return b.oursAt(l, r, c); },
      [&](int l, int r, int c) { return b.seed2At(l, r, c); }, lit);
  const Difference direct = compare(
      W, H, L, [&](int l, int r, int c) { return b.directAt(l, r, c); },
      [&](int l, int r, int c) { return b.cyclesDirectAt(l, r, c); }, lit);

  // The inter-reflected part: two bounces minus direct light, in each renderer. Concave regions:
  // where it is over 5 % of the direct light (the mean of the two renderers' figures), cast
  // shadows lit only by the rest of the scene included.
  auto indirectOurs = [](B x) { return [&x](int l, int r, int c) { return x.oursAt(l, r, c) - x.directAt(l, r, c); }; };
  auto indirectSeed2 = [&](int l, int r, int c) { return b.seed2At(l, r, c) - b.directAt(l, r, c); };
  auto indirectCycles = [&](int l, int r, int c) { return b.cyclesAt(l, r, c) - b.cyclesDirectAt(l, r, c); };
  auto concave = [&](int l, int r, int c) {
    if (!b.inside(r, c)) return false;
    const double i = (indirectOurs(b)(l, r, c) + indirectCycles(l, r, c)) / 2;
    const double d = (b.directAt(l, r, c) + b.cyclesDirectAt(l, r, c)) / 2;
    return i > 0.01 && i > 0.05 * d;
  };
  const Difference inter = compare(W, H, L, indirectOurs(b), indirectCycles, concave);
  const Difference interNoise = compare(W, H, L, indirectOurs(b), indirectSeed2, concave);

  // Cast shadows: the lit side (n.l > 0.1 with ours' normal) but direct light under half of a n.l.
  size_t considered = 0, agree = 0, shadowed = 0;
  for (int l = 0; l < L; ++l)
    for (int r = 0; r < H; ++r)
      for (int c = 0; c < W; ++c) {
        const size_t p = b.ours.pixel(r, c);
        const float nl = b.ours.normals[p].dot(lights[l]);
        if (!b.inside(r, c) || nl < 0.1f) continue;
        const float expect = b.ours.diffuseAlbedo[p][0] * nl;
        const bool x = b.directAt(l, r, c) < 0.5f * expect, y = b.cyclesDirectAt(l, r, c) < 0.5f * expect;
        ++considered, agree += x == y, shadowed += x;
      }
  const double shadowAgreement = considered ? double(agree) / considered : 0;

  // Ours' noise in one image: the two seeds' mean |difference| / sqrt 2.
  std::cout << "Cycles, Lambertian (" << W << " x " << H << " px, " << L << " lights, " << kBounces << " bounces; "
            << b.interior.agreeingCount << " interior pixels):\n"
            << "  normals: median " << b.normalAngles[b.normalAngles.size() / 2] << " deg, 99th percentile "
            << b.normalAngles[b.normalAngles.size() * 99 / 100] << " deg\n"
            << "  whole image: mean |ours - Cycles| " << pct(whole.relAbs()) << " of the mean " << whole.mean
            << " (signed " << pct(whole.relSigned()) << "; ours' noise " << pct(noise.relAbs() / std::sqrt(2.0))
            << ") over " << whole.pixels << " pixel-lights\n"
            << "  direct only: mean |ours - Cycles| " << pct(direct.relAbs()) << " (signed " << pct(direct.relSigned())
            << ")\n"
            << "  inter-reflected part over " << inter.pixels << " concave pixel-lights (mean " << inter.mean
            << "): mean (ours - Cycles) " << pct(inter.relSigned()) << ", mean |ours - Cycles| " << pct(inter.relAbs())
            << " per pixel (ours' noise: per pixel " << pct(interNoise.relAbs() / std::sqrt(2.0))
            << ", the mean's two seeds differ by " << pct(interNoise.relSigned()) << ")\n"
            << "  cast shadows: " << pct(shadowAgreement) << " agreement over " << considered
            << " lit-side pixel-lights, " << shadowed << " shadowed\n"
            << "  time: ours " << b.oursSeconds << " s (" << b.ours.rays << " rays), Cycles " << b.cycles.seconds
            << " s (two bounces and direct only)\n";

  EXPECT_LE(whole.relAbs(), 0.03);
  EXPECT_LE(direct.relAbs(), 0.01) << "direct light at pixel centres is deterministic in both";
  EXPECT_GT(inter.pixels, size_t(2000)) << "the scene needs concave regions";
  EXPECT_LE(std::fabs(inter.relSigned()), 0.05);
  EXPECT_GT(shadowed, size_t(1000)) << "the scene needs cast shadows";
  EXPECT_GE(shadowAgreement, 0.99);
  EXPECT_LT(noise.relAbs() / std::sqrt(2.0), 0.0125) << "ours is too noisy for the 3 % tolerance";
}

// A glossy dielectric (the sphere) and a rough metal (the torus) on the Lambertian ground, both
// at two bounces and with direct light only, per surface.
TEST(Cycles, GlossyDielectricAndMetalMeshesAgree) {
  if (blenderMajorVersion() == 0) GTEST_SKIP() << "blender is not on PATH (scripts/bootstrap.sh --test installs it)";
  // Blender 4 replaced the Principled BSDF (v2: other inputs, energy-conserving layers), which
  // neither the script nor cyclesPrincipledV1 describes; Debian 12 ships 3.4.
  if (blenderMajorVersion() >= 4)
    GTEST_SKIP() << "Blender " << blenderMajorVersion()
                 << "'s Principled BSDF is v2; this comparison models v1 (Blender 3.x)";
  const fs::path dir = clps::testing::freshTempDir("cycles-glossy");
  Material dielectric;
  dielectric.baseColor = {0.6f, 0.6f, 0.6f};
  dielectric.metallic = 0, dielectric.specular = 0.5f, dielectric.roughness = 0.3f, dielectric.sheen = 0,
  dielectric.clearcoat = 0;
  Material metal = dielectric;
  metal.baseColor = {0.8f, 0.8f, 0.8f};
  metal.metallic = 1, metal.roughness = 0.4f;
  const MeshScene scene = testScene(dielectric, metal, lambertian(0.7f));
  const std::vector<Vec3> lights = testLights();
  const int L = static_cast<int>(lights.size()), W = scene.width, H = scene.height;
  const BothRenders b = renderBoth(scene, lights, dir);
  ASSERT_TRUE(b.ok);

  // The surfaces apart by position: the sphere left of x = 5.5, the torus right, the ground at z = 0.
  enum Region { Sphere, Torus, Ground };
  auto region = [&](int r, int c) {
    const float z = b.ours.depth[b.ours.pixel(r, c)];
    return z < 0.3f ? Ground : c - (W - 1) / 2.0 < 5.5 ? Sphere : Torus;
  };
  const char* names[] = {"dielectric sphere", "metal torus", "ground"};
  const Material materials[] = {dielectric, metal, lambertian(0.7f)};
  // Cycles' BRDF over ours at a pixel under a light (1 on the Lambertian ground; 0 where ours is 0).
  std::vector<float> modelRatio(size_t(L) * W * H, 1.0f);
  for (int l = 0; l < L; ++l)
    for (int r = 0; r < H; ++r)
      for (int c = 0; c < W; ++c) {
        const Material& m = materials[region(r, c)];
        if (m.lambertian) continue;
        const Vec3 n = b.ours.normals[b.ours.pixel(r, c)];
        float f = 0;
        evaluateBrdf(PreparedMaterial(m), n, lights[l], {0, 0, 1}, 1, &f);
        modelRatio[(size_t(l) * H + r) * W + c] = f > 0 ? cyclesPrincipledV1(m, n, lights[l], {0, 0, 1}) / f : 0.0f;
      }
  auto ratio = [&](int l, int r, int c) { return modelRatio[(size_t(l) * H + r) * W + c]; };
  std::cout << "Cycles, glossy (" << W << " x " << H << " px, " << L << " lights, " << kBounces << " bounces):\n";
  std::map<int, Difference> wholeBy, directBy, noiseBy, modelDirectBy, modelWholeBy;
  for (int g : {Sphere, Torus, Ground}) {
    auto keep = [&](int l, int r, int c) {
      return b.inside(r, c) && region(r, c) == g && b.oursAt(l, r, c) > 0.02f && b.cyclesAt(l, r, c) > 0.02f;
    };
    wholeBy[g] = compare(
        W, H, L, [&](int l, int r, int c) { return b.oursAt(l, r, c); },
        [&](int l, int r, int c) { return b.cyclesAt(l, r, c); }, keep);
    noiseBy[g] = compare(
        W, H, L, [&](int l, int r, int c) { return b.oursAt(l, r, c); },
        [&](int l, int r, int c) { return b.seed2At(l, r, c); }, keep);
    auto keepDirect = [&](int l, int r, int c) {
      return b.inside(r, c) && region(r, c) == g && b.directAt(l, r, c) > 0.02f && b.cyclesDirectAt(l, r, c) > 0.02f;
    };
    directBy[g] = compare(
        W, H, L, [&](int l, int r, int c) { return b.directAt(l, r, c); },
        [&](int l, int r, int c) { return b.cyclesDirectAt(l, r, c); }, keepDirect);
    // Ours' direct light with Cycles' BRDF in place of ours (the same visibility and normal).
    modelDirectBy[g] = compare(
        W, H, L, [&](int l, int r, int c) { return b.directAt(l, r, c) * ratio(l, r, c); },
        [&](int l, int r, int c) { return b.cyclesDirectAt(l, r, c); }, keepDirect);
    modelWholeBy[g] = compare(
        W, H, L, [&](int l, int r, int c) { return b.oursAt(l, r, c) + b.directAt(l, r, c) * (ratio(l, r, c) - 1); },
        [&](int l, int r, int c) { return b.cyclesAt(l, r, c); }, keep);
    std::cout << "  " << names[g] << ": two bounces mean |ours - Cycles| " << pct(wholeBy[g].relAbs()) << " (signed "
              << pct(wholeBy[g].relSigned()) << ", ours' noise " << pct(noiseBy[g].relAbs() / std::sqrt(2.0))
              << ") over " << wholeBy[g].pixels << " pixel-lights; direct only " << pct(directBy[g].relAbs())
              << " (signed " << pct(directBy[g].relSigned()) << ") over " << directBy[g].pixels << "\n"
              << "    with Cycles' BRDF model for ours' direct light: direct " << pct(modelDirectBy[g].relAbs())
              << " (signed " << pct(modelDirectBy[g].relSigned()) << "), two bounces " << pct(modelWholeBy[g].relAbs())
              << " (signed " << pct(modelWholeBy[g].relSigned()) << ")\n";
  }
  std::cout << "  time: ours " << b.oursSeconds << " s (" << b.ours.rays << " rays), Cycles " << b.cycles.seconds
            << " s\n";

  // Direct light with Cycles' BRDF in ours' place: 0.01 % (sphere) and 0.13 % (torus) when
  // written. So the renderers see the same points, normals and shadows, the script sets Cycles up
  // as cyclesPrincipledV1 says, and the raw direct difference is the BRDF models' alone.
  for (int g : {Sphere, Torus}) {
    EXPECT_GT(modelDirectBy[g].pixels, size_t(1500)) << names[g];
    EXPECT_LE(modelDirectBy[g].relAbs(), 0.005) << names[g];
  }
  // The raw difference, measured when written (two bounces, mean |ours - Cycles|): sphere 22.4 %
  // (direct light alone 20.5 %, ours darker), torus 4.7 % (3.1 %), ground 2.7 %. Reasons:
  //  - dielectric, roughness 0.3: ours' Frostbite renormalisation scales the diffuse lobe by
  //    1 - 0.34 r (0.90) and the Fresnel coupling by (1 - F(n.l)) (1 - F(n.v)) (about 0.91 with
  //    F0 = 0.04), where Cycles' Burley diffuse has neither: -18 % on the diffuse, most of this
  //    surface's light;
  //  - metal, roughness 0.4: Burley's alpha_g = (0.5 + 0.5 r)^2 = 0.49 in ours' Smith G, alpha =
  //    r^2 = 0.16 in Cycles': more masking in ours away from the normal (G1 0.97 against 1.00 at 37 degrees);
  //    Schlick against Cycles' normalised dielectric Fresnel differs little at these angles;
  //  - ground: what the objects reflect onto it, with those BRDFs.
  // Tolerances: those figures plus about 3x ours' noise (0.7-1.4 % per image; Cycles' is ~0.4 %).
  EXPECT_LE(wholeBy[Sphere].relAbs(), 0.25);
  EXPECT_LE(wholeBy[Torus].relAbs(), 0.065);
  EXPECT_LE(wholeBy[Ground].relAbs(), 0.04);
  // With Cycles' BRDF for the direct light what remains is the inter-reflected light, which ours
  // reflects with its own BRDF at every vertex: 2.5 % (sphere), 1.7 % (torus) when written.
  EXPECT_LE(modelWholeBy[Sphere].relAbs(), 0.04);
  EXPECT_LE(modelWholeBy[Torus].relAbs(), 0.035);
  EXPECT_LT(noiseBy[Sphere].relAbs() / std::sqrt(2.0), 0.0125);
  EXPECT_LT(noiseBy[Torus].relAbs() / std::sqrt(2.0), 0.0125);
}
