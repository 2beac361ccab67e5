// Normal integration: a surface (depth map) from a normal map over any mask (docs/integration.md).
//
// Each mask pixel i carries four one-sided equations, one per 4-neighbour j inside the mask,
//   c_i (z_j - z_i) = t_i          (forward: right, down)     c_i (z_i - z_j) = t_i   (backward)
// multiplied through by c_i so that steep normals (n_z -> 0) weaken an equation instead of
// dividing by zero (as in Cao et al., "Bilateral normal integration", ECCV 2022):
//   orthographic  unknown z = height toward the camera (pixels); along a column step c = n_z,
//                 t = -n_x; along a row step (downward, y decreases) c = n_z, t = +n_y;
//   perspective   unknown log of the distance d along -z; u = col - cx, v = cy - row; c = f n_z -
//                 u n_x - v n_y (the cosine between the normal and the pixel's view ray, times
//                 its length), t = n_x along a column step, -n_y along a row step.
// The weighted least-squares solution is the surface:
//   Poisson     every equation weighted 1/2 (the classical least-squares integration);
//   Bilateral   iteratively reweighted (BiNI): w_forward = sigmoid(k (D_backward^2 - D_forward^2))
//               with D the current c-scaled differences, w_backward = 1 - w_forward, so that the
//               side with the larger jump stops pulling: depth steps and occluding boundaries
//               stay sharp where the normals' loop integrals say there is a jump.
// Each 4-connected component of the mask has its own unknown offset (orthographic: each
// component's mean height is 0) or scale (perspective: each component's median distance is f).
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "clps/ps/camera.hpp"

namespace clps::ps {

enum class IntegrationMethod { Poisson, Bilateral };
// "poisson" or "bilateral"; anything else throws clps::Error listing both.
IntegrationMethod parseIntegrationMethod(const std::string& name);
std::string integrationMethodName(IntegrationMethod method);

struct IntegrationOptions {
  IntegrationMethod method = IntegrationMethod::Poisson;
  Camera camera;
  double k = 2;             // bilateral: sharpness of the weights (BiNI's k)
  int maxIterations = 150;  // bilateral: reweighting iterations at most
  double tolerance = 1e-4;  // bilateral: stop when the energy changes by less than this fraction
};

// The integrated surface in camera coordinates (x right, y up, z toward the camera).
struct Surface {
  int width = 0, height = 0;
  Camera camera;                // resolved (principal point set)
  std::vector<float> z;         // [H][W] camera z of each pixel's surface point; NaN outside the domain
  std::vector<int> component;   // [H][W] 4-connected component, -1 outside the domain
  int components = 0;
  int iterations = 0;           // solves (Poisson: 1)
  double seconds = 0;           // time spent integrating
  bool inside(int row, int col) const { return component[static_cast<size_t>(row) * width + col] >= 0; }
  // The 3D point of pixel (row, col): orthographic x = col - (W-1)/2, y = (H-1)/2 - row (the
  // renderer's world coordinates); perspective x = u d / f, y = v d / f with d = -z.
  std::array<float, 3> point(int row, int col) const;
};

// normals [H][W][3] (x right, y up, z toward the camera), mask [H][W] (non-zero = integrate).
// Mask pixels whose normal has length < 0.5 (no estimate) are left out. Throws clps::Error for
// inconsistent sizes, an empty domain or bad options.
Surface integrateNormals(const std::vector<float>& normals, const std::vector<uint8_t>& mask, int width, int height,
                         const IntegrationOptions& options = {});

}  // namespace clps::ps
