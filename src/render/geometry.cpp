#include "clps/render/geometry.hpp"

#include <algorithm>
#include <cmath>

namespace clps::render {
namespace {

constexpr float kPi = 3.14159265358979f;

void addDetail(const Detail& d, float x, float y, float& z, float& zx, float& zy) {
  switch (d.kind) {
    case DetailKind::Waves:
      for (const Wave& w : d.waves) {
        const float arg = w.kx * x + w.ky * y + w.phase;
        z += w.amp * std::sin(arg);
        const float g = w.amp * std::cos(arg);
        zx += g * w.kx;
        zy += g * w.ky;
      }
      break;
    case DetailKind::Bumps:
      for (const Bump& b : d.bumps) {
        const float dx = x - b.x, dy = y - b.y, s2 = b.sigma * b.sigma;
        const float e = b.amp * std::exp(-(dx * dx + dy * dy) / (2 * s2));
        z += e;
        zx -= e * dx / s2;
        zy -= e * dy / s2;
      }
      break;
    case DetailKind::Crease: {
      const float dist = d.nx * x + d.ny * y - d.offset;
      const float sign = dist >= 0 ? 1.0f : -1.0f;
      z += d.amp * std::fabs(dist);
      zx += d.amp * sign * d.nx;
      zy += d.amp * sign * d.ny;
      break;
    }
    case DetailKind::Groove: {
      const float dist = d.nx * x + d.ny * y - d.offset, w2 = d.width * d.width;
      const float e = d.amp * std::exp(-dist * dist / (2 * w2));
      z -= e;
      zx += e * dist / w2 * d.nx;
      zy += e * dist / w2 * d.ny;
      break;
    }
    case DetailKind::Step:
      if (d.nx * x + d.ny * y - d.offset > 0) z += d.amp;
      break;
  }
}

// Value noise in [0, 1] on the integer lattice of seed `seed`, bilinear between lattice points.
float latticeNoise(uint64_t seed, float u, float v) {
  const float fu = std::floor(u), fv = std::floor(v), tu = u - fu, tv = v - fv;
  const auto iu = static_cast<int64_t>(fu), iv = static_cast<int64_t>(fv);
  auto at = [&](int64_t a, int64_t b) {
    return static_cast<float>(hashSeed(seed, static_cast<uint64_t>(a), static_cast<uint64_t>(b)) >> 40) / 16777216.0f;
  };
  const float top = at(iu, iv) + tu * (at(iu + 1, iv) - at(iu, iv));
  const float bottom = at(iu, iv + 1) + tu * (at(iu + 1, iv + 1) - at(iu, iv + 1));
  return top + tv * (bottom - top);
}

}  // namespace

float AlbedoPattern::factor(float x, float y) const {
  float t = 0;  // 0: darkest, 1: unchanged
  switch (kind) {
    case PatternKind::Noise: t = latticeNoise(seed, x / scale, y / scale); break;
    case PatternKind::Paint: t = latticeNoise(seed, x / scale, y / scale) > threshold ? 1.0f : 0.0f; break;
    case PatternKind::Stripes:
      t = std::fabs(std::sin(kPi * (nx * x + ny * y) / scale)) > threshold ? 1.0f : 0.0f;
      break;
  }
  return floor + (1 - floor) * t;
}

Material MaterialField::at(float x, float y) const {
  Material m = cellMaterial(x, y);
  // A pattern darkens at most to kMinPaintedBase: a dark paint pattern on a dark base stays a
  // surface a camera records, not black.
  for (const AlbedoPattern& p : patterns) {
    const float k = p.factor(x, y);
    for (float& c : m.baseColor) c = std::min(c, std::max(kMinPaintedBase, c * k));
  }
  return m;
}

Material MaterialField::cellMaterial(float x, float y) const {
  if (materials.empty()) return Material{};
  if (sites.size() < 2) return materials[0];
  size_t best = 0, second = 1;
  float d1 = 1e30f, d2 = 1e30f;
  for (size_t i = 0; i < sites.size(); ++i) {
    const float dx = x - sites[i][0], dy = y - sites[i][1], d = dx * dx + dy * dy;
    if (d < d1) {
      d2 = d1, second = best;
      d1 = d, best = i;
    } else if (d < d2) {
      d2 = d, second = i;
    }
  }
  if (blend <= 0) return materials[best];
  const float gap = std::sqrt(d2) - std::sqrt(d1);
  const float w = 0.5f * std::max(0.0f, 1 - gap / blend);
  return w > 0 ? Material::lerp(materials[best], materials[second], w) : materials[best];
}

bool evaluateShape(const Shape& s, float x, float y, float& z, float& zx, float& zy) {
  const float dx = x - s.cx, dy = y - s.cy;
  const float ca = std::cos(s.angle), sa = std::sin(s.angle);
  const float u = ca * dx + sa * dy, v = -sa * dx + ca * dy;  // shape frame
  float zu = 0, zv = 0;
  switch (s.kind) {
    case ShapeKind::Plane:
      z = s.cz + s.gx * dx + s.gy * dy;
      zx = s.gx, zy = s.gy;
      break;
    case ShapeKind::Ellipsoid: {
      const float q = (u * u) / (s.a * s.a) + (v * v) / (s.b * s.b);
      if (q >= 1 - 1e-6f) return false;
      const float root = std::sqrt(1 - q);
      z = s.cz + s.c * root;
      zu = -s.c * u / (s.a * s.a * root);
      zv = -s.c * v / (s.b * s.b * root);
      zx = ca * zu - sa * zv, zy = sa * zu + ca * zv;
      break;
    }
    case ShapeKind::Superquadric: {
      const float p = s.exponent, au = std::fabs(u) / s.a, av = std::fabs(v) / s.b;
      const float q = std::pow(au, p) + std::pow(av, p);
      if (q >= 1 - 1e-5f) return false;
      const float base = 1 - q, root = std::pow(base, 1 / p), common = s.c * root / base;  // c (1-q)^(1/p - 1)
      z = s.cz + s.c * root;
      zu = -common * std::pow(au, p - 1) * (u >= 0 ? 1.0f : -1.0f) / s.a;
      zv = -common * std::pow(av, p - 1) * (v >= 0 ? 1.0f : -1.0f) / s.b;
      zx = ca * zu - sa * zv, zy = sa * zu + ca * zv;
      break;
    }
    case ShapeKind::Blobs: {
      float h = -s.threshold, gx = 0, gy = 0;
      for (const Bump& b : s.blobs) {
        const float bx = dx - b.x, by = dy - b.y, s2 = b.sigma * b.sigma;
        const float e = b.amp * std::exp(-(bx * bx + by * by) / (2 * s2));
        h += e, gx -= e * bx / s2, gy -= e * by / s2;
      }
      if (h <= 0) return false;
      z = s.cz + h;
      zx = gx, zy = gy;
      break;
    }
    case ShapeKind::Bowl: {
      const float r2 = u * u + v * v, r = std::sqrt(r2);
      if (r < s.a) {
        const float q = r2 / (s.a * s.a);
        const float root = std::sqrt(std::max(1 - q, 1e-6f));
        z = s.cz - s.c * root;
        zu = s.c * u / (s.a * s.a * root);
        zv = s.c * v / (s.a * s.a * root);
      } else {
        const float t = r - s.a - s.rim;  // signed distance from the lip's tube centre line
        if (s.rim <= 0 || std::fabs(t) >= s.rim * (1 - 1e-4f)) return false;
        const float root = std::sqrt(s.rim * s.rim - t * t);
        z = s.cz + root;
        const float dr = -t / root;  // dz/dr
        zu = dr * u / r, zv = dr * v / r;
      }
      zx = ca * zu - sa * zv, zy = sa * zu + ca * zv;
      break;
    }
  }
  for (const Detail& d : s.details) addDetail(d, x, y, z, zx, zy);
  return true;
}

int evaluateScene(const SceneDescription& scene, float x, float y, float& z, float& zx, float& zy) {
  int best = -1;
  z = kNoSurface;
  for (size_t i = 0; i < scene.shapes.size(); ++i) {
    float zi, gx, gy;
    if (evaluateShape(scene.shapes[i], x, y, zi, gx, gy) && zi > z) {
      best = static_cast<int>(i), z = zi, zx = gx, zy = gy;
    }
  }
  return best;
}

SurfaceGrid rasterise(const SceneDescription& scene, int width, int height, double rotationDegrees,
                      bool edgeSubSamples) {
  SurfaceGrid g;
  g.width = width, g.height = height;
  const size_t n = static_cast<size_t>(width) * height;
  g.depth.assign(n, kNoSurface);
  g.normal.assign(n, Vec3{0, 0, 0});
  g.mask.assign(n, 0);
  g.material.resize(n);
  g.subIndex.assign(n, -1);
  // Exact quarter turns (as clps::ps::ViewRotation does).
  double c = std::cos(rotationDegrees * M_PI / 180), s = std::sin(rotationDegrees * M_PI / 180);
  const double turns = rotationDegrees / 90;
  if (turns == std::round(turns)) {
    static const double cs[4][2] = {{1, 0}, {0, 1}, {-1, 0}, {0, -1}};
    const long q = ((static_cast<long>(std::round(turns)) % 4) + 4) % 4;
    c = cs[q][0], s = cs[q][1];
  }
  const float cf = static_cast<float>(c), sf = static_cast<float>(s);
  // One surface sample at view position (x, y): the scene is looked up at Rz(-t) (x, y) and its
  // normal rotated by Rz(t).
  auto sample = [&](float x, float y, float& z, Vec3& nrm, Material& mat) {
    const float sx = cf * x + sf * y, sy = -sf * x + cf * y;
    float zx = 0, zy = 0;
    const int which = evaluateScene(scene, sx, sy, z, zx, zy);
    if (which < 0) return false;
    const Vec3 ns = Vec3{-zx, -zy, 1}.normalized();
    nrm = Vec3{cf * ns.x - sf * ns.y, sf * ns.x + cf * ns.y, ns.z};
    mat = scene.shapes[which].material.at(sx, sy);
    return true;
  };
  bool any = false;
  g.minDepth = 1e30f, g.maxDepth = -1e30f;
  for (int r = 0; r < height; ++r) {
    for (int col = 0; col < width; ++col) {
      float z;
      Vec3 nrm;
      Material mat;
      if (!sample(g.worldX(static_cast<float>(col)), g.worldY(static_cast<float>(r)), z, nrm, mat)) continue;
      const size_t i = g.index(r, col);
      g.depth[i] = z, g.normal[i] = nrm, g.mask[i] = 1, g.material[i] = PreparedMaterial(mat);
      g.minDepth = std::min(g.minDepth, z), g.maxDepth = std::max(g.maxDepth, z);
      any = true;
    }
  }
  if (!any) g.minDepth = g.maxDepth = 0;
  if (!edgeSubSamples) return g;
  // Edge pixels: the outline, creases (normals 25 degrees apart) and depth jumps over 1.5 px.
  static const float kOffsets[4][2] = {{-0.25f, -0.25f}, {0.25f, -0.25f}, {-0.25f, 0.25f}, {0.25f, 0.25f}};
  for (int r = 0; r < height; ++r) {
    for (int col = 0; col < width; ++col) {
      const size_t i = g.index(r, col);
      bool edge = false;
      static const int nb[4][2] = {{-1, 0}, {1, 0}, {0, -1}, {0, 1}};
      for (const auto& d : nb) {
        const int rr = r + d[0], cc = col + d[1];
        if (rr < 0 || rr >= height || cc < 0 || cc >= width) continue;
        const size_t j = g.index(rr, cc);
        if (g.mask[i] != g.mask[j]) edge = true;
        else if (g.mask[i] && (g.normal[i].dot(g.normal[j]) < 0.906f || std::fabs(g.depth[i] - g.depth[j]) > 1.5f))
          edge = true;
      }
      if (!edge) continue;
      SurfaceGrid::SubSamples sub{};
      int covered = 0;
      for (int k = 0; k < 4; ++k) {
        float z;
        Vec3 nrm;
        Material mat;
        // Offsets in (col, row); rows grow toward -y.
        const float x = g.worldX(col + kOffsets[k][0]), y = g.worldY(r + kOffsets[k][1]);
        sub.covered[k] = sample(x, y, z, nrm, mat) ? 1 : 0;
        if (sub.covered[k]) {
          sub.normal[k] = nrm, sub.depth[k] = z, sub.material[k] = PreparedMaterial(mat);
          ++covered;
        }
      }
      if (covered == 0 && !g.mask[i]) continue;  // background pixel with no coverage
      g.subIndex[i] = static_cast<int>(g.sub.size());
      g.sub.push_back(sub);
    }
  }
  return g;
}

// ---- random scenes --------------------------------------------------------------------------

MaterialField sampleMaterialField(Rng& rng, float cx, float cy, float extent, const SceneSampling& o) {
  MaterialField f;
  const double u = rng.uniform();
  if (u < 0.2) {  // one material
    f.materials.push_back(sampleMaterial(o.family, rng, o.colour, o.baseColour));
  } else {
    const float cell = static_cast<float>(rng.logUniform(o.minCellSize, o.maxCellSize));
    const int sites = std::clamp(static_cast<int>(kPi * extent * extent / (cell * cell)), 2, 64);
    for (int i = 0; i < sites; ++i) {
      const float r = extent * static_cast<float>(std::sqrt(rng.uniform())), a = static_cast<float>(rng.uniform(0, 2 * kPi));
      f.sites.push_back({cx + r * std::cos(a), cy + r * std::sin(a)});
      f.materials.push_back(sampleMaterial(o.family, rng, o.colour, o.baseColour));
    }
    f.blend = rng.chance(0.4) ? static_cast<float>(rng.uniform(1.0, cell)) : 0.0f;
  }
  if (o.patternChance > 0 && rng.chance(o.patternChance)) f.patterns.push_back(randomAlbedoPattern(rng));
  return f;
}

AlbedoPattern randomAlbedoPattern(Rng& rng) {
  AlbedoPattern p;
  const double kind = rng.uniform();
  p.kind = kind < 0.4 ? PatternKind::Noise : kind < 0.8 ? PatternKind::Paint : PatternKind::Stripes;
  p.floor = static_cast<float>(rng.logUniform(0.1, 0.6));  // up to 10:1 within a patch
  p.scale = static_cast<float>(rng.logUniform(0.7, 8.0));   // from single pixels to a few patches
  p.threshold = static_cast<float>(rng.uniform(0.3, 0.7));
  const float a = static_cast<float>(rng.uniform(0, 2 * kPi));
  p.nx = std::cos(a), p.ny = std::sin(a);
  p.seed = rng.next();
  return p;
}

namespace {

Detail randomWaves(Rng& rng, float scale) {
  Detail d;
  d.kind = DetailKind::Waves;
  const int octaves = rng.uniformInt(2, 5);
  const float slope = static_cast<float>(rng.uniform(0.05, 0.5));  // typical slope per octave
  for (int o = 0; o < octaves; ++o) {
    const float wavelength = static_cast<float>(rng.logUniform(3.0, std::max(6.0, 1.2 * scale)));
    for (int k = 0; k < 3; ++k) {
      Wave w;
      const float kk = 2 * kPi / wavelength, a = static_cast<float>(rng.uniform(0, 2 * kPi));
      w.kx = kk * std::cos(a), w.ky = kk * std::sin(a);
      w.phase = static_cast<float>(rng.uniform(0, 2 * kPi));
      w.amp = slope / kk * static_cast<float>(rng.uniform(0.3, 1.0)) / std::sqrt(static_cast<float>(octaves));
      d.waves.push_back(w);
    }
  }
  return d;
}

Detail randomLineDetail(Rng& rng, DetailKind kind, float cx, float cy, float extent) {
  Detail d;
  d.kind = kind;
  const float a = static_cast<float>(rng.uniform(0, 2 * kPi));
  d.nx = std::cos(a), d.ny = std::sin(a);
  d.offset = d.nx * cx + d.ny * cy + static_cast<float>(rng.uniform(-0.6, 0.6)) * extent;
  switch (kind) {
    case DetailKind::Crease: d.amp = static_cast<float>(rng.uniform(-1.0, 1.0)); break;
    case DetailKind::Groove:
      d.width = static_cast<float>(rng.uniform(0.5, 2.5));
      d.amp = static_cast<float>(rng.uniform(0.5, 3.0)) * d.width;
      break;
    case DetailKind::Step: d.amp = static_cast<float>(rng.uniform(-1, 1) * std::max(2.0f, 0.2f * extent)); break;
    default: break;
  }
  return d;
}

Detail randomBumps(Rng& rng, float cx, float cy, float extent) {
  Detail d;
  d.kind = DetailKind::Bumps;
  const int n = rng.uniformInt(1, 12);
  for (int i = 0; i < n; ++i) {
    Bump b;
    b.x = cx + static_cast<float>(rng.uniform(-1, 1)) * extent;
    b.y = cy + static_cast<float>(rng.uniform(-1, 1)) * extent;
    b.sigma = static_cast<float>(rng.logUniform(1.5, std::max(2.0f, 0.4f * extent)));
    b.amp = static_cast<float>(rng.uniform(-1, 1)) * b.sigma * static_cast<float>(rng.uniform(0.2, 1.2));
    d.bumps.push_back(b);
  }
  return d;
}

// Concave details (SceneSampling::concaveChance): cavities, Gaussian pits 0.7-2 times as deep as
// their width (walls up to ~50 degrees: they shadow themselves and light each other), and steep
// V folds (wall slopes 1-3).
void addConcaveDetails(Rng& rng, Shape& s, float extent) {
  if (rng.chance(0.6)) {
    Detail d;
    d.kind = DetailKind::Bumps;
    const int n = rng.uniformInt(1, 6);
    for (int i = 0; i < n; ++i) {
      Bump b;
      b.x = s.cx + static_cast<float>(rng.uniform(-0.7, 0.7)) * extent;
      b.y = s.cy + static_cast<float>(rng.uniform(-0.7, 0.7)) * extent;
      b.sigma = static_cast<float>(rng.logUniform(1.5, std::max(2.0f, 0.3f * extent)));
      b.amp = -b.sigma * static_cast<float>(rng.uniform(0.7, 2.0));
      d.bumps.push_back(b);
    }
    s.details.push_back(d);
  }
  if (rng.chance(0.6)) {
    const int folds = rng.uniformInt(1, 2);
    for (int i = 0; i < folds; ++i) {
      Detail d = randomLineDetail(rng, DetailKind::Crease, s.cx, s.cy, extent);
      d.amp = static_cast<float>(rng.uniform(1.0, 3.0));  // positive amp * |d|: a valley
      s.details.push_back(d);
    }
  }
}

void addRandomDetails(Rng& rng, Shape& s, float extent, const SceneSampling& o) {
  if (o.concaveChance > 0 && rng.chance(o.concaveChance)) addConcaveDetails(rng, s, extent);
  if (rng.chance(0.5)) s.details.push_back(randomWaves(rng, extent));
  if (rng.chance(0.3)) s.details.push_back(randomBumps(rng, s.cx, s.cy, extent));
  if (rng.chance(0.2)) s.details.push_back(randomLineDetail(rng, DetailKind::Crease, s.cx, s.cy, extent));
  if (rng.chance(0.25)) {
    const int grooves = rng.uniformInt(1, 3);
    for (int i = 0; i < grooves; ++i) s.details.push_back(randomLineDetail(rng, DetailKind::Groove, s.cx, s.cy, extent));
  }
  if (rng.chance(0.15)) s.details.push_back(randomLineDetail(rng, DetailKind::Step, s.cx, s.cy, extent));
}

Shape randomObject(Rng& rng, float size, float minExtent, float maxExtent, const SceneSampling& o) {
  Shape s;
  const float extent = static_cast<float>(rng.logUniform(minExtent, maxExtent));
  s.cx = static_cast<float>(rng.uniform(-0.5, 0.5)) * size;
  s.cy = static_cast<float>(rng.uniform(-0.5, 0.5)) * size;
  s.angle = static_cast<float>(rng.uniform(0, 2 * kPi));
  s.a = extent;
  s.b = extent * static_cast<float>(rng.uniform(0.4, 1.0));
  s.c = extent * static_cast<float>(rng.uniform(0.2, 1.2));
  const double u = rng.uniform();
  if (u < 0.25) {
    s.kind = ShapeKind::Ellipsoid;
    if (rng.chance(0.3)) s.b = s.c = s.a;  // a sphere
  } else if (u < 0.5) {
    s.kind = ShapeKind::Superquadric;
    s.exponent = static_cast<float>(rng.logUniform(1.2, 8.0));
  } else if (u < 0.85) {
    s.kind = ShapeKind::Blobs;
    const int n = rng.uniformInt(2, 8);
    float peak = 0;
    for (int i = 0; i < n; ++i) {
      Bump b;
      b.x = static_cast<float>(rng.uniform(-0.6, 0.6)) * extent;
      b.y = static_cast<float>(rng.uniform(-0.6, 0.6)) * extent;
      b.sigma = extent * static_cast<float>(rng.uniform(0.2, 0.5));
      b.amp = b.sigma * static_cast<float>(rng.uniform(0.8, 2.5));
      peak = std::max(peak, b.amp);
      s.blobs.push_back(b);
    }
    s.threshold = peak * static_cast<float>(rng.uniform(0.05, 0.4));
  } else {
    s.kind = ShapeKind::Bowl;
    s.b = s.a;
    s.c = extent * static_cast<float>(rng.uniform(0.3, 1.0));
    s.rim = extent * static_cast<float>(rng.uniform(0.05, 0.2));
    s.cz = s.c;
  }
  addRandomDetails(rng, s, extent, o);
  s.material = sampleMaterialField(rng, s.cx, s.cy, extent * 1.3f, o);
  return s;
}

Shape randomGround(Rng& rng, float size, const SceneSampling& o) {
  Shape p;
  p.kind = ShapeKind::Plane;
  const float tilt = static_cast<float>(rng.uniform(0, 0.6)), a = static_cast<float>(rng.uniform(0, 2 * kPi));
  p.gx = tilt * std::cos(a), p.gy = tilt * std::sin(a);
  p.cz = -static_cast<float>(rng.uniform(0, 0.3)) * size;
  p.material = sampleMaterialField(rng, 0, 0, size, o);
  return p;
}

}  // namespace

SceneDescription sampleScene(Rng& rng, int sizePixels, const SceneSampling& o) {
  SceneDescription scene;
  const float size = static_cast<float>(sizePixels);
  const double kind = rng.uniform();
  if (kind < 0.35) {  // objects against the empty background (outlines, overlaps)
    const int n = rng.uniformInt(1, 4);
    for (int i = 0; i < n; ++i) scene.shapes.push_back(randomObject(rng, size, 0.12f * size, 0.6f * size, o));
  } else if (kind < 0.55) {  // objects on a tilted ground: cast shadows, inter-reflections
    scene.shapes.push_back(randomGround(rng, size, o));
    const int n = rng.uniformInt(1, 4);
    for (int i = 0; i < n; ++i) {
      Shape s = randomObject(rng, size, 0.1f * size, 0.45f * size, o);
      s.cz += static_cast<float>(rng.uniform(-0.3, 0.1)) * s.c;
      scene.shapes.push_back(s);
    }
  } else if (kind < 0.8) {  // a crop of a large object: smooth curvature, maybe its outline
    Shape s = randomObject(rng, size, 0.6f * size, 2.5f * size, o);
    s.cx *= 1.5f, s.cy *= 1.5f;
    scene.shapes.push_back(s);
  } else {  // a detailed terrain filling the view
    Shape t = randomGround(rng, size, o);
    t.details.push_back(randomWaves(rng, size));
    addRandomDetails(rng, t, 0.5f * size, o);
    scene.shapes.push_back(t);
  }
  return scene;
}

SceneDescription suiteShape(SuiteShape shape, int sizePixels) {
  const float n = static_cast<float>(sizePixels);
  SceneDescription scene;
  Shape s;
  switch (shape) {
    case SuiteShape::Sphere:
      s.kind = ShapeKind::Ellipsoid;
      s.a = s.b = s.c = 0.42f * n;
      scene.shapes.push_back(s);
      break;
    case SuiteShape::Turtle: {
      // Shell: a flattened superquadric with bumps (scutes); head, four legs and a tail:
      // ellipsoids reaching out under the shell (their joins are creases and depth jumps).
      s.kind = ShapeKind::Superquadric;
      s.a = 0.3f * n, s.b = 0.24f * n, s.c = 0.16f * n, s.exponent = 2.4f;
      s.cz = 0.04f * n;
      Detail scutes;
      scutes.kind = DetailKind::Bumps;
      const float cells[7][2] = {{0, 0}, {0.15f, 0}, {-0.15f, 0}, {0.08f, 0.12f}, {-0.08f, 0.12f}, {0.08f, -0.12f}, {-0.08f, -0.12f}};
      for (const auto& c : cells) scutes.bumps.push_back({c[0] * n, c[1] * n, 0.012f * n, 0.045f * n});
      s.details.push_back(scutes);
      scene.shapes.push_back(s);
      auto limb = [&](float x, float y, float a, float b, float c, float angle) {
        Shape l;
        l.kind = ShapeKind::Ellipsoid;
        l.cx = x * n, l.cy = y * n, l.a = a * n, l.b = b * n, l.c = c * n, l.angle = angle;
        scene.shapes.push_back(l);
      };
      limb(0.36f, 0.0f, 0.09f, 0.07f, 0.08f, 0);  // head
      limb(0.2f, 0.22f, 0.1f, 0.05f, 0.05f, 0.8f);
      limb(0.2f, -0.22f, 0.1f, 0.05f, 0.05f, -0.8f);
      limb(-0.2f, 0.22f, 0.09f, 0.045f, 0.045f, 2.4f);
      limb(-0.2f, -0.22f, 0.09f, 0.045f, 0.045f, -2.4f);
      limb(-0.33f, 0.0f, 0.06f, 0.025f, 0.03f, 0);  // tail
      break;
    }
    case SuiteShape::Bowl:
      s.kind = ShapeKind::Bowl;
      s.a = s.b = 0.36f * n, s.c = 0.26f * n, s.rim = 0.05f * n, s.cz = 0.26f * n;
      scene.shapes.push_back(s);
      break;
  }
  return scene;
}

}  // namespace clps::render
