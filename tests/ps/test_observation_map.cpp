// The scalar reference of the observation maps (include/clps/ps/observation_map.hpp): the cell
// formula, the collision rule, patches with neighbours outside the image or the mask, and
// rotations (quarter turns are exact index permutations; other angles interpolate bicubically).
#include <gtest/gtest.h>

#include <cmath>

#include "clps/ps/observation_map.hpp"
#include "support/harness.hpp"

using namespace clps::ps;
using clps::testing::TestRng;

namespace {

// A random object: every pixel in the mask except a few holes; random unit lights with z > 0.
PhotometricData randomData(TestRng& rng, int width, int height, int lights) {
  PhotometricData d;
  d.width = width;
  d.height = height;
  d.images = rng.uniformVector(static_cast<size_t>(lights) * width * height, 0.f, 1.f);
  d.mask.assign(static_cast<size_t>(width) * height, 1);
  for (size_t p = 0; p < d.mask.size(); p += 7) d.mask[p] = 0;
  for (int j = 0; j < lights; ++j) {
    float x, y, z;
    do {
      x = rng.uniform(), y = rng.uniform();
    } while (x * x + y * y > 0.95f);
    z = std::sqrt(1 - x * x - y * y);
    d.lights.insert(d.lights.end(), {x, y, z});
  }
  return d;
}

// np.rot90 (counter-clockwise as displayed with row 0 on top; y up): out[r'][c'] = in[c'][W-1-r'].
PhotometricData rotate90(const PhotometricData& in) {
  PhotometricData o;
  o.width = in.height;
  o.height = in.width;
  const int n = in.numLights();
  o.images.resize(in.images.size());
  o.mask.resize(in.mask.size());
  for (int r = 0; r < o.height; ++r)
    for (int c = 0; c < o.width; ++c) {
      const int sr = c, sc = in.width - 1 - r;
      o.mask[r * o.width + c] = in.mask[sr * in.width + sc];
      for (int j = 0; j < n; ++j) o.images[(static_cast<size_t>(j) * o.height + r) * o.width + c] = in.value(j, sr, sc);
    }
  for (int j = 0; j < n; ++j) {  // (x, y) -> (-y, x)
    o.lights.insert(o.lights.end(), {-in.lights[3 * j + 1], in.lights[3 * j], in.lights[3 * j + 2]});
  }
  return o;
}

}  // namespace

TEST(ObservationMap, CellFormulaMatchesTheMethod) {
  const int w = 48;
  EXPECT_EQ(cellOf(-1, -1, w), 0);
  EXPECT_EQ(cellOf(1, -1, w), w - 1);
  EXPECT_EQ(cellOf(-1, 1, w), (w - 1) * w);
  EXPECT_EQ(cellOf(0, 0, w), 24 * w + 24);  // round(23.5) = 24: half away from zero
  // u = round((0.3 + 1) * 23.5) = round(30.55) = 31, v = round((-0.2 + 1) * 23.5) = round(18.8) = 19
  EXPECT_EQ(cellOf(0.3, -0.2, w), 19 * w + 31);
  EXPECT_EQ(cellOf(1.0000001, -1.0000001, w), w - 1);  // clamped
  EXPECT_EQ(cellOf(0, 0, 5), 2 * 5 + 2);
}

TEST(ObservationMap, EmptyCellsAreZeroAndTheLastLightOfACollisionWins) {
  const int w = 7;
  const float values[3] = {0.25f, 0.5f, 0.75f};
  const int cells[3] = {10, 3, 10};
  std::vector<float> map(w * w, -1.f);
  buildObservationMap(values, cells, 3, w, map.data());
  for (int i = 0; i < w * w; ++i) {
    if (i == 10) EXPECT_EQ(map[i], 0.75f);
    else if (i == 3) EXPECT_EQ(map[i], 0.5f);
    else EXPECT_EQ(map[i], 0.f) << i;
  }
}

TEST(ObservationMap, PixelMapHoldsEveryLightsValueDividedAlready) {
  TestRng rng;
  auto d = randomData(rng, 5, 4, 9);
  d.mask.assign(d.mask.size(), 1);
  MapGeometry g{11, 3};
  std::vector<float> map(g.mapFloats());
  pixelObservationMap(d, 2, 3, g, {}, map.data());
  const auto cells = lightCells(d.lights, g.w);
  for (int j = 0; j < d.numLights(); ++j) {
    bool overwritten = false;
    for (int k = j + 1; k < d.numLights(); ++k) overwritten |= cells[k] == cells[j];
    if (!overwritten) {
      EXPECT_EQ(map[cells[j]], d.value(j, 2, 3)) << "light " << j;
    }
  }
}

TEST(ObservationMap, PatchNeighboursOutsideTheImageOrMaskAreZeroMaps) {
  TestRng rng;
  auto d = randomData(rng, 6, 5, 13);
  d.mask.assign(d.mask.size(), 1);
  d.mask[1 * 6 + 1] = 0;  // row 1, column 1
  MapGeometry g{9, 5};
  std::vector<float> patch(g.patchFloats());
  buildPatch(d, 0, 0, g, {}, patch.data());  // corner: rows/cols -2, -1 are outside the image
  for (int i = 0; i < g.b; ++i)
    for (int k = 0; k < g.b; ++k) {
      const int r = i - 2, c = k - 2;
      const float* map = patch.data() + (i * g.b + k) * g.mapFloats();
      std::vector<float> expect(g.mapFloats());
      pixelObservationMap(d, r, c, g, {}, expect.data());  // zero outside the image or mask
      const bool inside = r >= 0 && c >= 0 && !(r == 1 && c == 1);
      double sum = 0;
      for (size_t t = 0; t < g.mapFloats(); ++t) {
        EXPECT_EQ(map[t], expect[t]);
        sum += std::fabs(map[t]);
      }
      EXPECT_EQ(sum > 0, inside) << "neighbour " << i << "," << k;
    }
}

// The rotation of the whole object by 90 degrees (np.rot90 + lights (x,y) -> (-y,x)) gives at the
// corresponding pixel the same patch as the rotation argument: spatial and light rotation agree.
TEST(ObservationMap, QuarterTurnEqualsTheRotatedObjectAndAnIndexPermutation) {
  TestRng rng;
  const auto d = randomData(rng, 9, 7, 31);
  const MapGeometry g{13, 5};
  const auto d90 = rotate90(d);
  const ViewRotation quarter = ViewRotation::ofDegrees(90);
  EXPECT_EQ(quarter.c, 0.0);
  EXPECT_EQ(quarter.s, 1.0);
  std::vector<float> rotated(g.patchFloats()), ofRotatedObject(g.patchFloats()), unrotated(g.patchFloats());
  for (int row = 0; row < d.height; ++row)
    for (int col = 0; col < d.width; ++col) {
      if (!d.inMask(row, col)) continue;
      buildPatch(d, row, col, g, quarter, rotated.data());
      buildPatch(d90, d.width - 1 - col, row, g, {}, ofRotatedObject.data());
      ASSERT_EQ(rotated, ofRotatedObject) << "pixel " << row << "," << col;
      // Index permutation: spatial (i, k) <- (b-1-k, i) ... i.e. the spatial axes turn one way,
      // the map axes the other: rotated[i][k][v][u] = unrotated[b-1-k][i][w-1-u][v]... derived:
      // lights (x,y)->(-y,x) moves cell (u,v) to (w-1-v, u); the neighbourhood samples
      // (row + k - h, col - (i - h)), which is unrotated patch index (k, b-1-i).
      buildPatch(d, row, col, g, {}, unrotated.data());
      const int b = g.b, w = g.w;
      for (int i = 0; i < b; ++i)
        for (int k = 0; k < b; ++k)
          for (int v = 0; v < w; ++v)
            for (int u = 0; u < w; ++u) {
              // rotated cell (u', v') = (w-1-v0, u0)  =>  v0 = w-1-u', u0 = v'
              const float expect = unrotated[((static_cast<size_t>(k) * b + (b - 1 - i)) * w + (w - 1 - u)) * w + v];
              ASSERT_EQ(rotated[((static_cast<size_t>(i) * b + k) * w + v) * w + u], expect)
                  << "pixel " << row << "," << col << " at " << i << "," << k << "," << v << "," << u;
            }
    }
}

TEST(ObservationMap, FullTurnsAndHalfTurnsAreExact) {
  TestRng rng;
  const auto d = randomData(rng, 8, 8, 17);
  const MapGeometry g{9, 3};
  std::vector<float> a(g.patchFloats()), b(g.patchFloats());
  buildPatch(d, 4, 3, g, ViewRotation::ofDegrees(360), a.data());
  buildPatch(d, 4, 3, g, {}, b.data());
  EXPECT_EQ(a, b);
  // Two quarter turns of the map equal one half turn.
  const auto c180 = lightCells(d.lights, g.w, ViewRotation::ofDegrees(180));
  const auto c0 = lightCells(d.lights, g.w);
  for (size_t j = 0; j < c0.size(); ++j) {
    const int u = c0[j] % g.w, v = c0[j] / g.w;
    // (x,y) -> (-x,-y): round((1-x)*h) = (w-1) - round((1+x)*h) except at exact ties.
    EXPECT_EQ(c180[j], (g.w - 1 - v) * g.w + (g.w - 1 - u)) << j;
  }
}

// Off quarter turns the neighbourhood is interpolated: Keys' cubic reproduces linear functions
// exactly, so an image that is linear in position gives the linear function at the rotated point.
TEST(ObservationMap, ArbitraryAngleSamplesTheRotatedGridBicubically) {
  PhotometricData d;
  d.width = 16;
  d.height = 14;
  d.lights = {0.f, 0.f, 1.f, 0.5f, 0.f, std::sqrt(0.75f)};
  d.mask.assign(d.pixels(), 1);
  d.images.resize(2 * d.pixels());
  for (int j = 0; j < 2; ++j)
    for (int r = 0; r < d.height; ++r)
      for (int c = 0; c < d.width; ++c) d.images[(j * d.height + r) * d.width + c] = 0.1f * c - 0.05f * r + j;
  const double t = 0.4;  // radians
  const ViewRotation rot = ViewRotation::ofAngle(t);
  const MapGeometry g{15, 5};
  std::vector<float> patch(g.patchFloats());
  const int row = 7, col = 8;
  buildPatch(d, row, col, g, rot, patch.data());
  const auto cells = lightCells(d.lights, g.w, rot);
  ASSERT_NE(cells[0], cells[1]);
  for (int i = 0; i < g.b; ++i)
    for (int k = 0; k < g.b; ++k) {
      const double dc = k - 2, dr = i - 2;
      const double sc = col + std::cos(t) * dc - std::sin(t) * dr, sr = row + std::sin(t) * dc + std::cos(t) * dr;
      for (int j = 0; j < 2; ++j)
        EXPECT_NEAR(patch[(i * g.b + k) * g.mapFloats() + cells[j]], 0.1 * sc - 0.05 * sr + j, 1e-5)
            << i << "," << k << " light " << j;
    }
  // The rotated light: (0.5, 0, z) by 0.4 rad lands at (0.5 cos t, 0.5 sin t).
  EXPECT_EQ(cells[1], cellOf(0.5 * std::cos(t), 0.5 * std::sin(t), g.w));
}

TEST(ObservationMap, LightSubsetKeepsOnlyThoseLightsInTheirOrder) {
  TestRng rng;
  auto d = randomData(rng, 5, 5, 20);
  const MapGeometry g{48, 3};
  std::vector<float> patch(g.patchFloats());
  const std::vector<int> subset = {7, 3, 12};
  buildPatch(d, 2, 2, g, {}, patch.data(), subset);
  const auto cells = lightCells(d.lights, g.w);
  const float* centre = patch.data() + 4 * g.mapFloats();
  int nonzero = 0;
  for (size_t t = 0; t < g.mapFloats(); ++t) nonzero += centre[t] != 0;
  EXPECT_LE(nonzero, 3);
  if (d.inMask(2, 2)) {
    EXPECT_EQ(centre[cells[12]], d.value(12, 2, 2));
  }
  EXPECT_THROW(buildPatch(d, 2, 2, g, {}, patch.data(), {20}), clps::Error);
}

TEST(ObservationMap, NormalsRotateLikeLights) {
  const float n[3] = {0.6f, 0.0f, 0.8f};
  const auto r = rotateAboutViewAxis(n, ViewRotation::ofDegrees(90));
  EXPECT_FLOAT_EQ(r[0], 0.f);
  EXPECT_FLOAT_EQ(r[1], 0.6f);
  EXPECT_FLOAT_EQ(r[2], 0.8f);
  const auto back = rotateAboutViewAxis(r.data(), ViewRotation::ofDegrees(-90));
  EXPECT_FLOAT_EQ(back[0], 0.6f);
  EXPECT_FLOAT_EQ(back[1], 0.f);
}
