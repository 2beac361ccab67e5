#include "clps/ps/report.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <set>
#include <sstream>

#include "clps/ps/dataset_io.hpp"
#include "clps/ps/outputs.hpp"
#include "clps/util/paths.hpp"

namespace fs = std::filesystem;

namespace clps::ps {

namespace {

constexpr double kBinDegrees = 2.0;  // the histograms' bin width

std::string html(const std::string& s) {
  std::string out;
  for (char c : s) {
    switch (c) {
      case '&': out += "&amp;"; break;
      case '<': out += "&lt;"; break;
      case '>': out += "&gt;"; break;
      case '"': out += "&quot;"; break;
      default: out += c;
    }
  }
  return out;
}

// A file-name part: letters, digits, '-', '_' and '.' kept, the rest '_'.
std::string fileSafe(const std::string& s) {
  std::string out;
  for (unsigned char c : s) out += std::isalnum(c) || c == '-' || c == '_' || c == '.' ? static_cast<char>(c) : '_';
  return out.empty() ? "object" : out;
}

std::string fixed(double v, int digits) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.*f", digits, v);
  return buf;
}

// The input shown: the image of the light nearest the view axis, scaled so that its 99th
// percentile in the mask is white, gamma 2.2 (how a photograph of it would look).
std::string encodeInputPng(const PhotometricData& d) {
  int best = 0;
  for (int j = 1; j < d.numLights(); ++j)
    if (d.lights[3 * j + 2] > d.lights[3 * best + 2]) best = j;
  const float* img = d.images.data() + static_cast<size_t>(best) * d.pixels();
  std::vector<float> inside;
  for (size_t p = 0; p < d.pixels(); ++p)
    if (d.mask[p]) inside.push_back(img[p]);
  float scale = 1;
  if (!inside.empty()) {
    const size_t k = std::min(inside.size() - 1, static_cast<size_t>(0.99 * inside.size()));
    std::nth_element(inside.begin(), inside.begin() + static_cast<std::ptrdiff_t>(k), inside.end());
    if (inside[k] > 0) scale = 1 / inside[k];
  }
  cv::Mat out(d.height, d.width, CV_8UC1);
  for (int r = 0; r < d.height; ++r)
    for (int c = 0; c < d.width; ++c) {
      const double v = std::clamp(static_cast<double>(img[static_cast<size_t>(r) * d.width + c]) * scale, 0.0, 1.0);
      out.at<uint8_t>(r, c) = static_cast<uint8_t>(std::lround(255 * std::pow(v, 1 / 2.2)));
    }
  return encodeImage(".png", out);
}

// Pixels per kBinDegrees bin up to errorMax, then one bin for the rest.
std::vector<int> histogram(const std::vector<float>& errors, double errorMax) {
  const int bins = static_cast<int>(std::ceil(errorMax / kBinDegrees));
  std::vector<int> h(static_cast<size_t>(bins) + 1, 0);
  for (float e : errors)
    if (e >= 0) ++h[static_cast<size_t>(std::min<double>(bins, std::floor(e / kBinDegrees)))];
  return h;
}

const char* kMethodColours[] = {"#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e", "#8c564b"};

// The histogram of each method's errors as lines over the bins (share of the object's pixels).
std::string histogramSvg(const std::vector<std::vector<int>>& hs, const std::vector<std::string>& methods, double errorMax) {
  const int W = 300, H = 150, left = 36, right = 8, top = 8, bottom = 28;
  double peak = 0.01;
  std::vector<std::vector<double>> shares;
  for (const auto& h : hs) {
    double total = 0;
    for (int v : h) total += v;
    std::vector<double> s;
    for (int v : h) s.push_back(total > 0 ? v / total : 0);
    for (double v : s) peak = std::max(peak, v);
    shares.push_back(s);
  }
  const size_t bins = hs.empty() ? 1 : hs[0].size();
  const double bw = static_cast<double>(W - left - right) / bins;
  auto y = [&](double v) { return top + (H - top - bottom) * (1 - v / peak); };
  std::ostringstream s;
  s << "<svg class=\"hist\" xmlns=\"http://www.w3.org/2000/svg\" width=\"" << W << "\" height=\"" << H
    << "\" viewBox=\"0 0 " << W << " " << H << "\" role=\"img\"><title>error histogram</title>";
  s << "<rect x=\"" << left << "\" y=\"" << top << "\" width=\"" << W - left - right << "\" height=\"" << H - top - bottom
    << "\" fill=\"#fafafa\" stroke=\"#999\"/>";
  for (double t : {0.0, 0.5, 1.0}) {
    const double deg = t * errorMax;
    const double x = left + bw * deg / kBinDegrees;
    s << "<text x=\"" << fixed(x, 1) << "\" y=\"" << H - bottom + 12 << "\" font-size=\"10\" text-anchor=\"middle\">"
      << fixed(deg, 0) << (t == 1.0 ? "+" : "") << "</text>";
  }
  s << "<text x=\"" << (left + W - right) / 2 << "\" y=\"" << H - 3 << "\" font-size=\"10\" text-anchor=\"middle\">angular error (deg)</text>";
  s << "<text x=\"" << left - 3 << "\" y=\"" << top + 9 << "\" font-size=\"10\" text-anchor=\"end\">" << fixed(100 * peak, 0)
    << "%</text><text x=\"" << left - 3 << "\" y=\"" << H - bottom << "\" font-size=\"10\" text-anchor=\"end\">0</text>";
  for (size_t m = 0; m < shares.size(); ++m) {
    s << "<polyline fill=\"none\" stroke-width=\"1.5\" stroke=\"" << kMethodColours[m % 6] << "\" points=\"";
    for (size_t b = 0; b < shares[m].size(); ++b)
      s << fixed(left + bw * b, 1) << "," << fixed(y(shares[m][b]), 1) << " " << fixed(left + bw * (b + 1), 1) << ","
        << fixed(y(shares[m][b]), 1) << " ";
    s << "\"><title>" << html(methods[m]) << "</title></polyline>";
  }
  s << "</svg>";
  return s.str();
}

std::string percent(double fraction) { return fixed(100 * fraction, 1); }

// A statistics cell: data-* names what it holds, for the browser test and any other reader.
std::string statCell(const std::string& object, const std::string& method, const char* stat, const std::string& text) {
  return "<td class=\"num\" data-object=\"" + html(object) + "\" data-method=\"" + html(method) + "\" data-stat=\"" + stat +
         "\">" + text + "</td>";
}

std::optional<double> parseNumber(const std::string& cell, const fs::path& path, int line, const std::string& column) {
  if (cell.empty()) return std::nullopt;
  try {
    size_t used = 0;
    const double v = std::stod(cell, &used);
    if (used == cell.size() && std::isfinite(v)) return v;
  } catch (const std::exception&) {
  }
  throw InputError(path.string() + ":" + std::to_string(line) + ": column " + column + ": '" + cell + "' is not a number");
}

std::vector<std::string> splitCsv(const std::string& line) {
  std::vector<std::string> cells(1);
  bool quoted = false;
  for (size_t i = 0; i < line.size(); ++i) {
    const char c = line[i];
    if (quoted) {
      if (c == '"' && i + 1 < line.size() && line[i + 1] == '"') cells.back() += '"', ++i;
      else if (c == '"') quoted = false;
      else cells.back() += c;
    } else if (c == '"') {
      quoted = true;
    } else if (c == ',') {
      cells.emplace_back();
    } else {
      cells.back() += c;
    }
  }
  for (auto& s : cells) {
    while (!s.empty() && std::isspace(static_cast<unsigned char>(s.back()))) s.pop_back();
    s.erase(0, std::min(s.size(), s.find_first_not_of(" \t")));
  }
  return cells;
}

}  // namespace

std::vector<ReferenceRow> readReferenceCsv(const fs::path& path) {
  const std::string text = readTextFile(path);
  std::istringstream in(text);
  std::string line;
  std::vector<std::string> header;
  std::vector<ReferenceRow> rows;
  int number = 0, headerLine = 0;
  while (std::getline(in, line)) {
    ++number;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.find_first_not_of(" \t") == std::string::npos || line[line.find_first_not_of(" \t")] == '#') continue;
    const auto cells = splitCsv(line);
    if (header.empty()) {
      header = cells;
      headerLine = number;
      for (const char* required : {"object", "method", "mean_deg"})
        if (std::find(header.begin(), header.end(), required) == header.end())
          throw InputError(path.string() + ":" + std::to_string(number) + ": the header has no column '" + required +
                           "' (needs object, method, mean_deg; optional median_deg, under_10deg, under_20deg)");
      for (const auto& h : header)
        if (h != "object" && h != "method" && h != "mean_deg" && h != "median_deg" && h != "under_10deg" && h != "under_20deg")
          throw InputError(path.string() + ":" + std::to_string(number) + ": unknown column '" + h +
                           "' (known: object, method, mean_deg, median_deg, under_10deg, under_20deg)");
      continue;
    }
    if (cells.size() != header.size())
      throw InputError(path.string() + ":" + std::to_string(number) + ": " + std::to_string(cells.size()) + " cells, the header (line " +
                       std::to_string(headerLine) + ") has " + std::to_string(header.size()));
    ReferenceRow r;
    for (size_t i = 0; i < header.size(); ++i) {
      const std::string& h = header[i];
      if (h == "object") r.object = cells[i];
      else if (h == "method") r.method = cells[i];
      else if (h == "mean_deg") r.mean = parseNumber(cells[i], path, number, h);
      else if (h == "median_deg") r.median = parseNumber(cells[i], path, number, h);
      else if (h == "under_10deg") r.under10 = parseNumber(cells[i], path, number, h);
      else if (h == "under_20deg") r.under20 = parseNumber(cells[i], path, number, h);
    }
    for (const auto& f : {r.under10, r.under20})
      if (f && (*f < 0 || *f > 1))
        throw InputError(path.string() + ":" + std::to_string(number) + ": under_10deg and under_20deg are fractions in [0, 1]");
    if (r.object.empty() || r.method.empty())
      throw InputError(path.string() + ":" + std::to_string(number) + ": object and method must not be empty");
    rows.push_back(r);
  }
  if (header.empty()) throw InputError(path.string() + ": no header line (object,method,mean_deg,...)");
  return rows;
}

EvaluationReport::EvaluationReport(ReportOptions options) : o_(std::move(options)) {
  if (!(o_.errorMax > 0) || !std::isfinite(o_.errorMax)) throw Error("report: the error scale's maximum must be a positive number");
}

void EvaluationReport::addObject(const PhotometricData& data, const std::vector<MethodResult>& results) {
  Object o;
  o.name = data.name;
  o.file = std::to_string(objects_.size() + 1) + "-" + fileSafe(data.name);
  o.width = data.width, o.height = data.height, o.images = data.numLights();
  o.hasTruth = data.hasNormals();
  pictures_.push_back({o.file + "-input.png", encodeInputPng(data)});
  if (o.hasTruth) pictures_.push_back({o.file + "-truth.png", encodeNormalPng(data.normals, data.mask, data.width, data.height, 8)});
  for (size_t m = 0; m < results.size(); ++m) {
    const MethodResult& r = results[m];
    if (std::find(methods_.begin(), methods_.end(), r.method) == methods_.end()) methods_.push_back(r.method);
    o.methods.push_back(r.method);
    o.stats.push_back(r.stats);
    const std::string prefix = o.file + "-m" + std::to_string(m + 1);
    pictures_.push_back({prefix + "-normal.png", encodeNormalPng(r.normals, data.mask, data.width, data.height, 8)});
    if (o.hasTruth) {
      pictures_.push_back({prefix + "-error.png", encodeErrorMapPng(r.errors, data.width, data.height, o_.errorMax)});
      o.histograms.push_back(histogram(r.errors, o_.errorMax));
    }
  }
  objects_.push_back(std::move(o));
}

std::vector<OutputFile> EvaluationReport::files() const {
  std::ostringstream h;
  h << "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>" << html(o_.title) << "</title>\n<style>\n"
    << "body{font-family:sans-serif;margin:1.5em;color:#222}table{border-collapse:collapse;margin:0.5em 0 1.5em}"
       "td,th{border:1px solid #ccc;padding:3px 7px;vertical-align:top}th{background:#f0f0f0}td.num{text-align:right;"
       "font-variant-numeric:tabular-nums}tr.mean td{font-weight:bold;border-top:2px solid #888}td.ref{color:#555;"
       "background:#f8f8f0}figure{display:inline-block;margin:0 6px 6px 0;text-align:center;font-size:12px}"
       "figure img{max-width:220px;max-height:220px;image-rendering:pixelated;display:block;min-width:96px}"
       ".legend span{display:inline-block;width:14px;height:3px;margin:0 4px 3px 10px}#clps-status{color:#555;font-size:12px}\n"
    << "</style></head><body>\n<h1>" << html(o_.title) << "</h1>\n";
  if (!o_.description.empty()) h << "<p>" << html(o_.description) << "</p>\n";

  // The reference's figures of (object, method).
  std::map<std::pair<std::string, std::string>, ReferenceRow> reference;
  std::vector<std::string> referenceMethods;
  for (const auto& r : o_.reference) {
    reference[{r.object, r.method}] = r;
    if (std::find(referenceMethods.begin(), referenceMethods.end(), r.method) == referenceMethods.end())
      referenceMethods.push_back(r.method);
  }

  // Summary: per object and method mean, median, <10, <20; the mean row; the reference's means.
  h << "<h2>Summary</h2>\n<table id=\"summary\"><tr><th rowspan=\"2\">object</th>";
  for (const auto& m : methods_) h << "<th colspan=\"4\">" << html(m) << "</th>";
  for (const auto& m : referenceMethods) h << "<th colspan=\"4\" class=\"ref\">" << html(m) << " (reference)</th>";
  h << "</tr><tr>";
  for (size_t i = 0; i < methods_.size() + referenceMethods.size(); ++i)
    h << "<th>mean&deg;</th><th>median&deg;</th><th>&lt;10&deg; %</th><th>&lt;20&deg; %</th>";
  h << "</tr>\n";
  auto referenceCells = [&](const std::string& object) {
    std::string cells;
    for (const auto& m : referenceMethods) {
      auto it = reference.find({object, m});
      auto cell = [&](const std::optional<double>& v, bool share) {
        return "<td class=\"num ref\">" + (it != reference.end() && v ? (share ? percent(*v) : fixed(*v, 2)) : std::string("&ndash;")) + "</td>";
      };
      const ReferenceRow none;
      const ReferenceRow& r = it != reference.end() ? it->second : none;
      cells += cell(r.mean, false) + cell(r.median, false) + cell(r.under10, true) + cell(r.under20, true);
    }
    return cells;
  };
  std::vector<ErrorStats> sums(methods_.size());
  std::vector<int> counts(methods_.size(), 0);
  for (const auto& o : objects_) {
    h << "<tr><td><a href=\"#" << html(o.file) << "\">" << html(o.name) << "</a></td>";
    for (size_t mi = 0; mi < methods_.size(); ++mi) {
      const auto it = std::find(o.methods.begin(), o.methods.end(), methods_[mi]);
      if (it == o.methods.end() || !o.hasTruth) {
        h << "<td colspan=\"4\">&ndash;</td>";
        continue;
      }
      const ErrorStats& s = o.stats[static_cast<size_t>(it - o.methods.begin())];
      h << statCell(o.name, methods_[mi], "mean", fixed(s.mean, 2)) << statCell(o.name, methods_[mi], "median", fixed(s.median, 2))
        << statCell(o.name, methods_[mi], "under10", percent(s.under10)) << statCell(o.name, methods_[mi], "under20", percent(s.under20));
      sums[mi].mean += s.mean, sums[mi].median += s.median, sums[mi].under10 += s.under10, sums[mi].under20 += s.under20;
      ++counts[mi];
    }
    h << referenceCells(o.name) << "</tr>\n";
  }
  // The mean row: the mean of the objects' figures, as clps-eval's table.
  h << "<tr class=\"mean\"><td>mean</td>";
  for (size_t mi = 0; mi < methods_.size(); ++mi) {
    if (!counts[mi]) {
      h << "<td colspan=\"4\">&ndash;</td>";
      continue;
    }
    const double n = counts[mi];
    h << statCell("mean", methods_[mi], "mean", fixed(sums[mi].mean / n, 2))
      << statCell("mean", methods_[mi], "median", fixed(sums[mi].median / n, 2))
      << statCell("mean", methods_[mi], "under10", percent(sums[mi].under10 / n))
      << statCell("mean", methods_[mi], "under20", percent(sums[mi].under20 / n));
  }
  h << referenceCells("mean") << "</tr>\n</table>\n";
  if (!o_.referenceSource.empty())
    h << "<p>Reference figures: " << html(o_.referenceSource) << " (the mean row's are the reference's own mean row).</p>\n";

  // Per object: the pictures, the figures, the histogram.
  h << "<h2>Objects</h2>\n<table id=\"objects\"><tr><th>object</th><th>input</th>";
  if (!objects_.empty() && objects_.front().hasTruth) h << "<th>ground truth</th>";
  h << "<th>methods: normals, errors (0 to " << fixed(o_.errorMax, 0) << "&deg;), figures</th><th>error histogram</th></tr>\n";
  for (const auto& o : objects_) {
    h << "<tr id=\"" << html(o.file) << "\"><td><b>" << html(o.name) << "</b><br>" << o.width << " &times; " << o.height << ", "
      << o.images << " images</td><td><figure><img src=\"" << html(o.file) << "-input.png\" alt=\"input of " << html(o.name)
      << "\"><figcaption>input (light nearest the view axis)</figcaption></figure></td>";
    if (o.hasTruth)
      h << "<td><figure><img src=\"" << html(o.file) << "-truth.png\" alt=\"ground truth of " << html(o.name)
        << "\"><figcaption>ground truth</figcaption></figure></td>";
    h << "<td>";
    for (size_t m = 0; m < o.methods.size(); ++m) {
      const std::string prefix = o.file + "-m" + std::to_string(m + 1);
      h << "<div><figure><img src=\"" << html(prefix) << "-normal.png\" alt=\"" << html(o.methods[m])
        << " normals\"><figcaption>" << html(o.methods[m]) << ": normals</figcaption></figure>";
      if (o.hasTruth) {
        const ErrorStats& s = o.stats[m];
        h << "<figure><img src=\"" << html(prefix) << "-error.png\" alt=\"" << html(o.methods[m])
          << " error map\"><figcaption>" << html(o.methods[m]) << ": mean " << fixed(s.mean, 2) << "&deg;, median "
          << fixed(s.median, 2) << "&deg;, &lt;10&deg; " << percent(s.under10) << " %, &lt;20&deg; " << percent(s.under20)
          << " %</figcaption></figure>";
      }
      h << "</div>";
    }
    h << "</td><td>";
    if (o.hasTruth) {
      h << histogramSvg(o.histograms, o.methods, o_.errorMax) << "<div class=\"legend\">";
      for (size_t m = 0; m < o.methods.size(); ++m)
        h << "<span style=\"background:" << kMethodColours[m % 6] << "\"></span>" << html(o.methods[m]);
      h << "</div>";
    } else {
      h << "no ground truth";
    }
    h << "</td></tr>\n";
  }
  h << "</table>\n";
  // Says whether every picture loaded (a person sees it at the bottom; the browser test reads it).
  h << "<p id=\"clps-status\">pictures: loading&hellip;</p>\n<script>\n"
       "window.addEventListener('load', function () {\n"
       "  var imgs = Array.prototype.slice.call(document.images), broken = imgs.filter(function (i) {\n"
       "    return !i.complete || i.naturalWidth === 0 || i.naturalHeight === 0; });\n"
       "  var s = document.getElementById('clps-status');\n"
       "  s.textContent = broken.length ? 'pictures: ' + broken.length + ' of ' + imgs.length + ' did not load: ' +\n"
       "    broken.map(function (i) { return i.getAttribute('src'); }).join(', ') : 'pictures: all ' + imgs.length + ' loaded';\n"
       "  s.dataset.images = imgs.length; s.dataset.broken = broken.length;\n"
       "});\n</script>\n</body></html>\n";

  std::vector<OutputFile> out = pictures_;
  nlohmann::json manifest;
  manifest["files"] = nlohmann::json::array({"index.html", "report.json"});
  for (const auto& p : pictures_) manifest["files"].push_back(p.name);
  manifest["objects"] = nlohmann::json::array();
  for (const auto& o : objects_) {
    nlohmann::json j = {{"object", o.name}, {"methods", nlohmann::json::object()}};
    for (size_t m = 0; m < o.methods.size(); ++m)
      if (o.hasTruth) j["methods"][o.methods[m]] = toJson(o.stats[m]);
    manifest["objects"].push_back(j);
  }
  out.push_back({"index.html", h.str()});
  out.push_back({"report.json", manifest.dump(2) + "\n"});
  return out;
}

void EvaluationReport::write(const fs::path& folder) const {
  const auto out = files();
  // An earlier report's files that this one does not produce (its report.json lists them).
  std::vector<std::string> stale;
  if (paths::exists(folder / "report.json")) {
    try {
      std::set<std::string> now;
      for (const auto& f : out) now.insert(f.name);
      const nlohmann::json earlier = nlohmann::json::parse(readTextFile(folder / "report.json"));
      for (const auto& name : earlier.at("files"))
        if (name.is_string() && !now.count(name.get<std::string>()) && name.get<std::string>().find('/') == std::string::npos)
          stale.push_back(name.get<std::string>());
    } catch (const nlohmann::json::exception&) {
      // Not a report's manifest: nothing is removed.
    }
  }
  writeOutputFiles(folder, out, stale);
}

}  // namespace clps::ps
