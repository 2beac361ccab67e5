// Directional lights of a rendered scene: what the renderer uses, and what is written for the
// tools to read (the two differ by the simulated calibration error).
#pragma once

#include <array>
#include <filesystem>
#include <vector>

#include "clps/render/random.hpp"

namespace clps::render {

struct LightSet {
  std::vector<Vec3> directions;                 // unit, z > 0, as rendered
  std::vector<std::array<float, 3>> intensities;  // per light, per channel (R, G, B), as rendered
  size_t size() const { return directions.size(); }
};

// `count` directions spread uniformly over the upper hemisphere (a Fibonacci spiral in z, so the
// spread is even for any count), turned about the view axis by `azimuth` (radians), each moved by
// a random rotation of about `jitterDegrees` (Gaussian, per axis) as CyclesPS' jitter; the
// elevation is kept >= `minElevationDegrees` above the horizon.
std::vector<Vec3> uniformHemisphere(int count, double azimuth, double jitterDegrees, Rng& rng,
                                    double minElevationDegrees = 1.0);

// Directions within `maxAngleDegrees` of the view axis, uniform over that cap, like the
// DiLiGenT rig's 96 lights (within about 43 degrees): a Fibonacci spiral over the cap.
std::vector<Vec3> uniformCap(int count, double maxAngleDegrees, double azimuth);

// Reads directions from a text file of rows "x y z" (DiLiGenT's light_directions.txt); rows are
// normalised (clps::ps's parser and checks, so the errors name file and line).
std::vector<Vec3> readLightDirections(const std::filesystem::path& path);

// Per-light intensities: grey (all channels equal) drawn uniformly in [lo, hi], or per channel
// independently when `colour`.
std::vector<std::array<float, 3>> randomIntensities(size_t count, double lo, double hi, bool colour, Rng& rng);

// Per-light intensities log-uniform in [ratio^-1/2, ratio^1/2] (a rig whose brightest light is
// `ratio` times its dimmest at most): grey, or per channel independently when `colour`.
std::vector<std::array<float, 3>> logUniformIntensities(size_t count, double ratio, bool colour, Rng& rng);

// A direction moved by a random rotation of about `sigmaDegrees` (Gaussian tangent offset).
Vec3 perturbDirection(const Vec3& d, double sigmaDegrees, Rng& rng);

// Angle to the view axis, degrees.
double angleToViewAxisDegrees(const Vec3& d);

}  // namespace clps::render
