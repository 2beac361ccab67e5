// Classical calibrated photometric stereo under the Lambertian model (docs/classical.md).
//   lstsq:  Woodham's least squares over all lights: b = argmin ||L b - I||, n = b / |b|.
//   robust: per pixel, the observations are ranked by value; the darkest fraction (attached and
//           cast shadows) and the brightest fraction (specular highlights) are discarded, and least
//           squares runs on the rest (at least 3 observations are kept).
// Normals are [height][width][3], unit inside the mask, zero outside (and where the system is
// degenerate, e.g. a pixel dark under every light).
#pragma once

#include <string>
#include <vector>

#include "clps/ps/observation_map.hpp"

namespace clps::ps {

std::vector<float> solveLeastSquares(const PhotometricData& data);

struct RobustOptions {
  double dropDarkest = 0.25;    // fraction of each pixel's observations discarded as shadowed
  double dropBrightest = 0.10;  // fraction discarded as specular
};
std::vector<float> solveRobust(const PhotometricData& data, const RobustOptions& options = {});

// Lambertian albedo given normals (any method's): per pixel the rho minimising
// sum_j (I_j - rho n.l_j)^2 over the lights with n.l_j > 0.1; [height][width], 0 where none.
std::vector<float> albedoFromNormals(const PhotometricData& data, const std::vector<float>& normals);

}  // namespace clps::ps
