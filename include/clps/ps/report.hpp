// The evaluation report (docs/report.md): a folder with index.html and the PNG files beside it,
// for a person to look at: per object its input (one image), each method's normal map, the
// ground truth, each method's error map with its colour scale and error histogram (inline SVG),
// and per method mean / median / share under 10 and 20 degrees; then the summary table with the
// mean row and, where given, reference figures (--reference FILE.csv, readReferenceCsv). Works
// offline: nothing is loaded from elsewhere. clps-eval --report and clps-infer --report write it.
#pragma once

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "clps/ps/evaluation.hpp"
#include "clps/ps/observation_map.hpp"
#include "clps/util/atomic_file.hpp"

namespace clps::ps {

// Reference figures, one row per (object, method): a paper's per-object table. CSV with a header
// naming its columns, in any order: object and method and mean_deg are required; median_deg,
// under_10deg, under_20deg (fractions, as eval.csv) are optional, and so is any cell (empty: not
// given). Lines starting with # are comments. The object "mean" is the reference's mean row.
struct ReferenceRow {
  std::string object, method;
  std::optional<double> mean, median, under10, under20;
};
// Throws InputError naming the file and line for anything else.
std::vector<ReferenceRow> readReferenceCsv(const std::filesystem::path& path);

struct ReportOptions {
  std::string title = "clps evaluation";
  std::string description;  // one line under the title (root, options)
  double errorMax = 45.0;   // degrees at the top of the error maps' colour scale
  std::vector<ReferenceRow> reference;
  std::string referenceSource;  // the reference file's name, shown with its figures
};

// One method's result on an object.
struct MethodResult {
  std::string method;          // e.g. "lstsq", "unet4d K_test 12"
  std::vector<float> normals;  // [H][W][3]
  std::vector<float> errors;   // [H][W] degrees, negative = not evaluated (angularErrorMap)
  ErrorStats stats;
};

class EvaluationReport {
 public:
  explicit EvaluationReport(ReportOptions options);
  // One object: its pictures are encoded now (only they and the figures are kept).
  void addObject(const PhotometricData& data, const std::vector<MethodResult>& results);
  // index.html and the pictures, for writeOutputFiles; names of an earlier report's files that
  // this one does not produce are `stale` (listed in its report.json).
  std::vector<OutputFile> files() const;
  // Writes the report into `folder` in one step (all of it or nothing; an earlier report's files
  // that this one does not produce are removed).
  void write(const std::filesystem::path& folder) const;

 private:
  struct Object {
    std::string name, file;  // name for people, prefix of its pictures' file names
    int width = 0, height = 0, images = 0;
    std::vector<std::string> methods;
    std::vector<ErrorStats> stats;
    std::vector<std::vector<int>> histograms;  // per method: pixels per 2-degree bin up to errorMax, then the rest
    bool hasTruth = false;
  };
  ReportOptions o_;
  std::vector<Object> objects_;
  std::vector<OutputFile> pictures_;
  std::vector<std::string> methods_;  // every method, in first-seen order
};

}  // namespace clps::ps
