// A rendered "own capture" (docs/capture.md): an object and the two calibration spheres under the
// same distant lights, written as a user's camera would leave them (no light files), with the
// truth beside them for tests.
//
// The spheres are rendered analytically, supersampled, by the orthographic camera or a pinhole:
//   mirror  each light is a uniform disc of angular radius `lightRadiusDeg` (an LED or a small
//           diffuser); a subsample whose reflected view ray falls inside it reads reflectance *
//           lightRadiance * intensity, else reflectance * a dim room (brighter above);
//   matte   Lambertian: albedo * intensity * max(0, n . l).
// The object is the project's renderer (renderScene: orthographic).
#pragma once

#include <filesystem>
#include <vector>

#include "clps/ps/camera.hpp"
#include "clps/render/lights.hpp"
#include "clps/render/scene_io.hpp"

namespace clps::render {

enum class SphereTarget { Mirror, Matte };

struct CalibrationTarget {
  SphereTarget kind = SphereTarget::Mirror;
  // The sphere's image: centre and radius in pixels (perspective: a unit sphere on the view ray
  // through the centre, at the distance where its angular radius is atan(radius / focal)).
  double col = 0, row = 0, radius = 50;
  ps::Camera camera;  // resolved by the renderer
  double reflectance = 0.9;     // mirror: reflectance; matte: albedo
  double lightRadiusDeg = 2.5;  // mirror
  double lightRadiance = 1.5;   // mirror: value of the light's disc per unit intensity (about saturating)
  double environment = 0.05;    // mirror: the room's value (x 1 at the horizon, x 3 straight up)
  int supersample = 8;          // subsamples per pixel side
};

struct TargetImages {
  int width = 0, height = 0;
  std::vector<float> images;  // [n][H][W][3] in [0, 1]: exposure applied, clipped
  std::vector<uint8_t> mask;  // pixel centres that see the sphere
};
TargetImages renderCalibrationTarget(const CalibrationTarget& target, int width, int height, const LightSet& lights,
                                     double exposure);

struct CaptureRequest {
  SceneRequest object;
  CalibrationTarget chrome, matte;  // chrome.kind Mirror, matte.kind Matte
};
// Writes <folder>/object (images 001.png.., mask.png, Normal_gt.mat), <folder>/chrome (images,
// mask.png), <folder>/matte (images only: the sphere is detected) and <folder>/truth (lights.txt
// in the generic layout naming the object's images, intensities scaled to mean 1; depth.npy: the
// object's height, NaN outside; capture.json). `folder` must not exist; written whole or not at all.
void writeRenderedCapture(const std::filesystem::path& folder, const CaptureRequest& request);

}  // namespace clps::render
