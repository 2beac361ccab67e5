#include "clps/ps/camera.hpp"

#include <cmath>

namespace clps::ps {

Camera Camera::resolved(int width, int height) const {
  Camera c = *this;
  if (std::isnan(c.cx)) c.cx = 0.5 * (width - 1);
  if (std::isnan(c.cy)) c.cy = 0.5 * (height - 1);
  return c;
}

std::array<double, 3> Camera::ray(double col, double row) const {
  if (!perspective()) return {0, 0, -1};
  const double d[3] = {col - cx, cy - row, -focal};
  const double len = std::sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
  return {d[0] / len, d[1] / len, d[2] / len};
}

}  // namespace clps::ps
