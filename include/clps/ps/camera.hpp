// The camera of a capture (conventions.md: x right, y up, z toward the camera; the camera looks
// down -z). Orthographic when focal == 0; else a pinhole at the origin with the focal length and
// principal point in pixels (column, row; NaN: the image centre). Pixel centres are integers.
#pragma once

#include <array>
#include <limits>

namespace clps::ps {

struct Camera {
  double focal = 0;
  double cx = std::numeric_limits<double>::quiet_NaN(), cy = std::numeric_limits<double>::quiet_NaN();
  bool perspective() const { return focal > 0; }
  // The principal point with NaN replaced by the centre of a width x height image.
  Camera resolved(int width, int height) const;
  // Unit direction of the view ray through pixel (col, row), from the camera into the scene:
  // (0, 0, -1) for the orthographic camera.
  std::array<double, 3> ray(double col, double row) const;
};

}  // namespace clps::ps
