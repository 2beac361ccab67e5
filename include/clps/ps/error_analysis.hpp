// Per-pixel error analysis (clps-infer / clps-eval --analysis; docs/inputs.md, "Error analysis"):
// an object's angular errors binned by what the pixel saw, from the raw images (the file's
// values before the division by the light's intensity, PhotometricData::rawImages) over the
// lights in use:
//   - brightest level: the pixel's largest grey value over the lights, in 8-bit-equivalent
//     levels (fraction of full scale x 255; a 16-bit value v is v / 257), bins [0, 5), [5, 10),
//     [10, 20), [20, 50), [50, 100), [100, 255]: for 8-bit files the grey levels 0-4, 5-9, ...;
//   - brightness decile: the scored pixels sorted by that level (ties in row-major order), in
//     ten groups of equal size (pixel i of n in decile floor(10 i / n));
//   - tilt: the ground-truth normal's angle to the view axis, [0, 20), [20, 40), [40, 60),
//     [60, 75), [75, 90] degrees;
//   - dark lights: the fraction of the lights in which the pixel's grey value is below
//     `darkFraction` (2%) of the object's brightest value (the largest over the mask and the
//     lights), [0, 10), [10, 25), [25, 50), [50, 75), [75, 100] percent.
// Each bin: pixels, mean and median error, and its share of the object's mean (pixels x mean /
// all pixels: what the bin costs the object's mean).
#pragma once

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "clps/ps/evaluation.hpp"
#include "clps/ps/observation_map.hpp"

namespace clps::ps {

struct ErrorBin {
  std::string label;     // "5-9", "20-40", "1 (darkest)"
  double lo = 0, hi = 0;  // the bin's range in its table's unit ([lo, hi); deciles: the levels in it)
  ErrorStats stats;
  double shareOfMean = 0;  // degrees of the object's mean error that this bin contributes
};

struct ErrorTable {
  std::string key, title, unit;  // key: JSON name ("brightest_level"); unit of lo and hi
  std::vector<ErrorBin> bins;
};

struct ErrorAnalysis {
  int bitDepth = 0;            // the files' (PhotometricData::bitDepth)
  int lights = 0;              // lights in use
  double objectBrightest = 0;  // 8-bit-equivalent level
  double darkFraction = 0.02;
  double darkLevel = 0;        // objectBrightest x darkFraction
  ErrorStats all;              // every scored pixel
  std::vector<ErrorTable> tables;  // brightest level, brightness decile, tilt, dark lights
};

// Levels of the file's bit depth per 8-bit-equivalent level: 1 for 8-bit, 257 for 16-bit, 0 when
// the files are float or of mixed depths (no integer levels).
double nativeLevelsPer8Bit(int bitDepth);

// `errorMap` as angularErrorMap returns it (negative: not scored). Needs data.rawImages and
// data.normals; throws clps::Error without them.
ErrorAnalysis analyseErrors(const PhotometricData& data, const std::vector<float>& errorMap, double darkFraction = 0.02);

nlohmann::json toJson(const ErrorAnalysis& a);
// The tables in Markdown, under a heading line "### `title`".
std::string toMarkdown(const ErrorAnalysis& a, const std::string& title);

}  // namespace clps::ps
