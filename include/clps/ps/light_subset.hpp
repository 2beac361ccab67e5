// Light subsets: which of an object's loaded lights a run uses (clps-infer and clps-eval
// --light-subset; docs/inputs.md, "Light subsets"). Applied after loading (and after --drop /
// --drop-first and clps-eval's per-object protocol), before any method runs, so every method sees
// the same images.
//   even:N   N lights spread evenly over the directions (farthest-point sampling, below)
//   first:N  the first N loaded lights
//   A,B,C    these images (1-based numbers in the folder's list, as --drop), in the folder's order
//   all      every loaded light (the default)
#pragma once

#include <string>
#include <vector>

#include "clps/ps/observation_map.hpp"

namespace clps::ps {

struct LightSubset {
  enum class Kind { All, Even, First, List };
  Kind kind = Kind::All;
  int count = 0;             // Even, First: N
  std::vector<int> numbers;  // List: 1-based image numbers, ascending
  std::string spec = "all";  // as written on the command line
};

// Parses a subset as above. Throws clps::Error naming the option for junk, N < 3 (least squares
// needs 3 lights), numbers below 1 and repeated numbers.
LightSubset parseLightSubset(const std::string& spec);

// Farthest-point sampling of `n` of the unit directions `lights` ([L][3]): first the light
// nearest the view axis (largest z), then repeatedly the light whose smallest angle to those
// chosen is largest; ties go to the lowest index. Returns the indices ascending.
std::vector<int> evenlySpreadLights(const std::vector<float>& lights, int n);

// The 0-based indices (ascending) into `data`'s lights that `s` selects. Throws InputError when N
// exceeds the loaded lights or a listed image is not loaded (beyond the folder, or dropped).
std::vector<int> chooseLights(const LightSubset& s, const PhotometricData& data);

// `data` reduced to the lights `indices` (in that order): images, raw images, directions, file
// names and image numbers (filled in from the positions when `data` had none).
PhotometricData selectLights(const PhotometricData& data, const std::vector<int>& indices);

// `data` with the subset `s` applied (returned as is for All).
PhotometricData applyLightSubset(PhotometricData data, const LightSubset& s);

}  // namespace clps::ps
