// Light calibration from calibration spheres (docs/capture.md): directions from a mirror (chrome)
// sphere, relative intensities from a matte (Lambertian) sphere, for distant lights.
//
// Sphere: from its mask (the largest blob of a given mask, or detected: Otsu's threshold on the
// brightest value of each pixel over the images, up to its 99th percentile). The outline points are the midpoints between
// mask pixels and their 4-neighbours outside it.
//   orthographic  a circle fit (Kasa's algebraic fit) gives centre and radius in pixels;
//   perspective   the outline's view rays r_i form the cone tangent to the sphere around its
//                 centre direction c at half-angle b: c . r_i = cos b, fitted linearly as m . r_i = 1
//                 (c = m / |m|, cos b = 1 / |m|); the sphere has radius 1 at distance 1 / sin b (the
//                 light directions do not depend on its size).
// Highlight: grey = mean of the channels; inside the mask the pixels above half-way between the
// median and the peak form blobs (8-connected); the blob holding the peak is the highlight,
// weighted by (value - threshold): sub-pixel, saturated or not.
// Direction: for each highlight pixel, the surface normal n where its view ray meets the sphere
// and v the direction back to the camera give the mirror direction l = 2 (n . v) n - v; the light
// is their mean with the same weights, normalised. (Averaging directions, not positions: an
// orthographic mirror sphere maps equal image areas to equal solid angles of l, so the mean over a
// light's disc is its centre; the image centroid would be biased by the sphere's curvature.)
// Intensities: matte pixels with n . v >= 0.3 and n . l_j >= 0.1 that are not saturated, per
// channel: e_jc = sum I n.l / sum (n.l)^2 (Lambertian with a uniform grey albedo), then scaled so
// that the mean over the lights and channels is 1. An e_jc below half an 8-bit level (a black
// matte image or channel) is an error naming the image: its light's intensity cannot be estimated.
// The matte images must have the chrome images' size (the same camera).
#pragma once

#include <array>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "clps/ps/camera.hpp"
#include "clps/ps/dataset_io.hpp"

namespace clps::ps {

// The images of a calibration (or object) folder in light order: the names in filenames.txt when
// present (a regular file, as every input), else every regular .png/.tif/.tiff/.exr/.pgm/.ppm/.jpg
// file (extensions in any case) sorted by name, except names starting with "mask". Throws
// clps::Error naming the folder or file when there is none or it cannot be read.
std::vector<std::string> listImageFolder(const std::filesystem::path& folder);

// The sphere of a calibration target in the image.
struct CalibrationSphere {
  Camera camera;                         // resolved
  double col = 0, row = 0, radius = 0;   // orthographic: the fitted circle (pixels)
  std::array<double, 3> centre{};        // perspective: the centre (radius 1)
  double residualPx = 0;                 // RMS distance of the outline points from the fit
  size_t outlinePoints = 0;
  std::vector<uint8_t> mask;             // [H][W]
  int width = 0, height = 0;
  // Where the view ray through (col, row) meets the sphere: the unit normal there and the unit
  // direction back to the camera. False when the ray misses.
  bool normalAt(double col, double row, std::array<double, 3>& n, std::array<double, 3>& v) const;
};
// `source` names the mask in messages. Throws InputError when the mask has no blob of at least 50
// pixels or its outline is not a circle (ellipse in perspective) within 1.5 pixels RMS.
CalibrationSphere fitCalibrationSphere(const std::vector<uint8_t>& mask, int width, int height, const Camera& camera,
                                       const std::string& source);
// A mask from the images themselves: Otsu's threshold on the per-pixel maximum over the images
// (grey; its histogram up to the 99th percentile), the largest 8-connected blob, its holes filled.
std::vector<uint8_t> detectSphereMask(const std::vector<FloatImage>& images);

struct Highlight {
  double col = 0, row = 0;  // weighted centroid
  std::vector<std::array<double, 3>> samples;  // the highlight's pixels: column, row, weight
  int pixels = 0, saturated = 0;
  double peak = 0, background = 0;
  std::vector<std::string> warnings;
};
// Locates the highlight of one mirror-sphere image; throws InputError naming `source` for no
// highlight, several highlights, one on the outline, or one too large to localise.
Highlight locateHighlight(const FloatImage& image, const CalibrationSphere& sphere, const std::string& source);

struct CalibratedLight {
  std::string chromeImage, matteImage;
  std::array<double, 3> direction{};
  std::array<double, 3> intensity{1, 1, 1};
  Highlight highlight;
  double uncertaintyDeg = 0;       // direction change for a highlight shift of its position uncertainty
  double matteResidual = 0;        // relative RMS residual of the Lambertian fit (0 without a matte sphere)
  size_t mattePixels = 0;
};
struct LightCalibration {
  CalibrationSphere chrome, matte;
  bool hasMatte = false;
  std::vector<CalibratedLight> lights;
  std::vector<std::string> warnings;  // each names its image
};

struct CalibrationInput {
  std::filesystem::path chromeFolder, matteFolder;  // matteFolder empty: intensities 1
  std::filesystem::path chromeMask, matteMask;      // empty: <folder>/mask.png when present, else detected
  Camera camera;
};
LightCalibration calibrateLights(const CalibrationInput& input);

// The text of the generic layout's lights file (docs/inputs.md): one "<name> lx ly lz r g b" line
// per light, `names` in light order (relative to the file's folder). Throws InputError naming
// `fileName` for another number of names or a name the file cannot hold (white space, a control
// character, a leading '#').
std::string genericLightsText(const LightCalibration& calibration, const std::vector<std::string>& names,
                              const std::string& fileName);
nlohmann::json calibrationJson(const LightCalibration& calibration);

}  // namespace clps::ps
