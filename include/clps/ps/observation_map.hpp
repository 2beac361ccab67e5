// Photometric data of one object and the paper's observation maps, as scalar host code: the
// reference every device kernel (kernels/observation_map.cl) is tested against, and the code the
// renderer (src/render) calls to build training samples.
//
// Conventions (docs/conventions.md): directions in camera coordinates, x right, y up, z toward the
// camera; images are stored row 0 at the top, so image "up" is +y (row index grows toward -y).
//
// Observation map of one pixel (w x w, one channel; docs/method.md):
//   cell of a direction d: u = round((d_x + 1)(w - 1) / 2), v = round((d_y + 1)(w - 1) / 2)
//   (round half away from zero; clamped to [0, w-1] for |d_x|, |d_y| a rounding error above 1),
//   O[v][u] = I_j / L_j for every light j (the data below already holds I_j / L_j); empty cells 0.
//   Collision: when two lights fall into one cell, the LAST light in light order wins (what the
//   authors' code does). Rows of the map are v (d_y grows with the row index of the map).
//
// Patch (one sample of the network): the b x b spatial neighbourhood of a pixel, [b][b][w][w]
// (docs/kernels.md: spatial row, spatial column, map row v, map column u). Spatial row i covers
// image row py + (i - b/2) (image rows, i.e. downward); neighbours outside the image or outside the
// mask are zero maps.
//
// Rotation by angle t (radians, counter-clockwise as seen by the camera, i.e. x toward y) about the
// view axis, for test-time rotation ensembles and training augmentation alike:
//   - light directions are rotated exactly (d' = Rz(t) d) before the cells are computed;
//   - the patch is that of the image rotated by t about the centre pixel: neighbour (i, k) with
//     offset (dc, dr) = (k - b/2, i - b/2) samples the original image at
//       column px + cos t * dc - sin t * dr,  row py + sin t * dc + cos t * dr
//     with bicubic interpolation (Keys' kernel, a = -0.5, taps clamped to the image border) of
//     every light's value; the neighbour's mask is the nearest pixel's (outside the image: no
//     pixel, zero map). Exactly at integer positions the interpolation returns the pixel itself;
//   - the target normal is rotated like the lights (rotateAboutViewAxis).
//   Multiples of 90 degrees use exact cosines and sines (0, +-1), so those rotations are exact
//   index permutations of the unrotated maps.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

namespace clps::ps {

// All images of one object under its lights, reduced to the values the method uses.
struct PhotometricData {
  int width = 0, height = 0;
  // [numLights][height][width]: grey value of each pixel under light j, already divided by the
  // light's intensity (grey = mean over R, G, B of channel / channel intensity; docs/method.md).
  std::vector<float> images;
  // [numLights][3]: unit light directions (x right, y up, z toward the camera).
  std::vector<float> lights;
  // [height][width]: 1 inside the object, 0 outside.
  std::vector<uint8_t> mask;
  // [height][width][3]: ground-truth unit normals, zero outside the mask; empty when unknown.
  std::vector<float> normals;
  // [numLights][height][width] or empty: the same pixels before the division by the intensity,
  // grey = mean over R, G, B of the file's values as fractions of full scale (8-bit / 255,
  // 16-bit / 65535, float as stored). Kept only on request (LoadOptions::keepRawImages), for the
  // error analysis's grey levels (error_analysis.hpp).
  std::vector<float> rawImages;
  // Bits per channel of the image files: 8, 16, 32 (float) or 64 (double); 0 when they differ or
  // the data did not come from files.
  int bitDepth = 0;
  // Where the data came from and what was done to it (messages, reports).
  std::string name;
  std::vector<std::string> imageFiles;  // one per light, in light order (may be empty)
  std::vector<int> imageNumbers;        // 1-based position of each in the folder's list (may be empty)
  std::vector<std::string> warnings;    // e.g. light vectors that had to be normalised

  int numLights() const { return static_cast<int>(lights.size() / 3); }
  bool hasNormals() const { return !normals.empty(); }
  size_t pixels() const { return static_cast<size_t>(width) * height; }
  float value(int light, int row, int col) const { return images[(static_cast<size_t>(light) * height + row) * width + col]; }
  bool inMask(int row, int col) const {
    return row >= 0 && row < height && col >= 0 && col < width && mask[static_cast<size_t>(row) * width + col] != 0;
  }
  size_t maskedPixels() const;
  // Throws clps::Error when the sizes of the arrays disagree with width, height and the lights.
  void checkConsistent() const;
};

// Size of the maps and of the spatial patch (defaults of the paper: w = 48, b = 5).
struct MapGeometry {
  int w = 48;  // observation map side
  int b = 5;   // spatial patch side (odd)
  size_t mapFloats() const { return static_cast<size_t>(w) * w; }
  size_t patchFloats() const { return static_cast<size_t>(b) * b * w * w; }
};

// cos and sin of an angle, exact (0, +-1) at multiples of 90 degrees.
struct ViewRotation {
  double c = 1, s = 0;
  static ViewRotation ofAngle(double radians);
  static ViewRotation ofDegrees(double degrees);
  bool isIdentity() const { return c == 1 && s == 0; }
};

// d' = Rz(t) d: x' = c x - s y, y' = s x + c y, z' = z.
std::array<float, 3> rotateAboutViewAxis(const float d[3], const ViewRotation& r);

// The map cell of a direction: index v * w + u (see the header comment for the formula).
int cellOf(double dx, double dy, int w);

// Cell of every light after rotating it by `r` ([numLights], index v * w + u).
std::vector<int> lightCells(const std::vector<float>& lights, int w, const ViewRotation& r = {});

// One observation map from per-light values and their cells: out[w*w] is zeroed, then
// out[cells[j]] = values[j] for j = 0..n-1 in order (the last light of a collision wins).
void buildObservationMap(const float* values, const int* cells, int numLights, int w, float* out);

// One pixel's map from the data (no rotation of the neighbourhood: the pixel itself), lights
// rotated by `r`. A pixel outside the mask gives a zero map.
void pixelObservationMap(const PhotometricData& data, int row, int col, const MapGeometry& g, const ViewRotation& r,
                         float* out);

// Samples every light's value at image position (col, row) (fractional: bicubic; see the header
// comment). Returns false, leaving `values` untouched, when the nearest pixel is outside the image
// or the mask. `values` has numLights floats. Accumulates in double.
bool sampleLightValues(const PhotometricData& data, double col, double row, float* values);

// Image position of neighbour (i, k) of the patch around (row py, column px) rotated by `r`.
struct SamplePosition {
  double col, row;
};
SamplePosition patchSamplePosition(int py, int px, int i, int k, int b, const ViewRotation& r);

// The b x b patch of maps around pixel (row, col), [b][b][w][w], rotated by `r`. When
// `lightSubset` is non-empty, only those lights (indices, in that order) enter the maps, e.g.
// a training-time random subset; the collision rule then follows the subset's order.
void buildPatch(const PhotometricData& data, int row, int col, const MapGeometry& g, const ViewRotation& r,
                float* out, const std::vector<int>& lightSubset = {});

// Dense tile of per-pixel maps, [tileH][tileW][w][w]: map (ty, tx) is that of pixel
// (y0 + ty, x0 + tx) of the image rotated by `r` about the point (centreRow, centreCol), i.e. it
// samples the original at centre + R(-t) (pixel - centre) (the patch formula with the offset
// taken from the centre); lights rotated by `r`. Zero maps outside the image or the mask. With
// the identity rotation, map (ty, tx) = pixelObservationMap(y0 + ty, x0 + tx).
void tileObservationMaps(const PhotometricData& data, int y0, int x0, int tileH, int tileW, double centreRow,
                         double centreCol, const MapGeometry& g, const ViewRotation& r, float* out,
                         const std::vector<int>& lightSubset = {});

// Pixels inside the mask, in row-major order, as (row, col) pairs.
std::vector<std::array<int, 2>> maskedPixelList(const PhotometricData& data);

}  // namespace clps::ps
