#include "clps/ps/light_calibration.hpp"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>

#include "clps/util/paths.hpp"

namespace clps::ps {
namespace fs = std::filesystem;

namespace {

constexpr double kMinMatteIntensity = 0.5 / 255;

using V3 = std::array<double, 3>;
double dot(const V3& a, const V3& b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
double angleDeg(const V3& a, const V3& b) { return std::acos(std::clamp(dot(a, b), -1.0, 1.0)) * 180 / M_PI; }

std::string fmt(double v, int digits = 2) {
  char b[32];
  std::snprintf(b, sizeof b, "%.*f", digits, v);
  return b;
}
std::string at(double col, double row) { return "(column " + fmt(col, 1) + ", row " + fmt(row, 1) + ")"; }

// Solves the 3 x 3 system a x = b by Cramer's rule; false when singular.
bool solve3(const double a[3][3], const double b[3], double x[3]) {
  auto det = [](const double m[3][3]) {
    return m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1]) - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0]) +
           m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0]);
  };
  const double d = det(a);
  if (!(std::fabs(d) > 1e-300)) return false;
  for (int k = 0; k < 3; ++k) {
    double m[3][3];
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) m[i][j] = j == k ? b[i] : a[i][j];
    x[k] = det(m) / d;
  }
  return true;
}

// 8-connected blobs of the pixels where `in` is true: a label per pixel (-1 outside) and sizes.
std::vector<int> blobs(const std::vector<uint8_t>& in, int w, int h, std::vector<int>& sizes) {
  std::vector<int> label(in.size(), -1), stack;
  sizes.clear();
  for (size_t p0 = 0; p0 < in.size(); ++p0) {
    if (!in[p0] || label[p0] >= 0) continue;
    const int id = static_cast<int>(sizes.size());
    sizes.push_back(0);
    label[p0] = id, stack.assign(1, static_cast<int>(p0));
    while (!stack.empty()) {
      const int p = stack.back();
      stack.pop_back();
      ++sizes[id];
      const int r = p / w, c = p % w;
      for (int dr = -1; dr <= 1; ++dr)
        for (int dc = -1; dc <= 1; ++dc) {
          const int qr = r + dr, qc = c + dc;
          if (qr < 0 || qr >= h || qc < 0 || qc >= w) continue;
          const int q = qr * w + qc;
          if (in[q] && label[q] < 0) label[q] = id, stack.push_back(q);
        }
    }
  }
  return label;
}

// The largest blob of `mask` with its holes filled (background not reachable from the border).
std::vector<uint8_t> largestBlobFilled(const std::vector<uint8_t>& mask, int w, int h, int& size) {
  std::vector<int> sizes;
  const auto label = blobs(mask, w, h, sizes);
  if (sizes.empty()) return size = 0, std::vector<uint8_t>(mask.size(), 0);
  const int best = static_cast<int>(std::max_element(sizes.begin(), sizes.end()) - sizes.begin());
  std::vector<uint8_t> out(mask.size(), 1), outside(mask.size(), 0);
  for (size_t p = 0; p < mask.size(); ++p) outside[p] = label[p] != best;
  std::vector<int> bg;
  const auto bgLabel = blobs(outside, w, h, bg);
  std::vector<uint8_t> touches(bg.size(), 0);
  for (int r = 0; r < h; ++r)
    for (int c = 0; c < w; ++c)
      if ((r == 0 || c == 0 || r == h - 1 || c == w - 1) && outside[r * w + c]) touches[bgLabel[r * w + c]] = 1;
  size = 0;
  for (size_t p = 0; p < mask.size(); ++p) {
    if (outside[p] && touches[bgLabel[p]]) out[p] = 0;
    size += out[p];
  }
  return out;
}

std::vector<float> greyOf(const FloatImage& im) {
  std::vector<float> g(static_cast<size_t>(im.width) * im.height);
  for (size_t p = 0; p < g.size(); ++p) {
    float s = 0;
    for (int c = 0; c < im.channels; ++c) s += im.data[p * im.channels + c];
    g[p] = s / im.channels;
  }
  return g;
}

bool outlinePixel(const std::vector<uint8_t>& m, int w, int h, int r, int c) {
  if (r == 0 || c == 0 || r == h - 1 || c == w - 1) return true;
  return !m[(r - 1) * w + c] || !m[(r + 1) * w + c] || !m[r * w + c - 1] || !m[r * w + c + 1];
}

std::vector<FloatImage> readImages(const fs::path& folder, const std::vector<std::string>& names) {
  std::vector<FloatImage> out;
  for (const auto& n : names) {
    out.push_back(readImage(folder / n));
    if (out.back().width != out.front().width || out.back().height != out.front().height)
      throw InputError((folder / n).string() + ": " + std::to_string(out.back().width) + " x " +
                       std::to_string(out.back().height) + ", but " + (folder / names.front()).string() + " is " +
                       std::to_string(out.front().width) + " x " + std::to_string(out.front().height));
  }
  return out;
}

CalibrationSphere sphereOf(const fs::path& folder, const fs::path& maskFile, const std::vector<FloatImage>& images,
                           const Camera& camera, std::string& maskSource) {
  const int w = images.front().width, h = images.front().height;
  fs::path m = maskFile;
  if (m.empty() && paths::exists(folder / "mask.png")) m = folder / "mask.png";
  if (!m.empty()) {
    maskSource = m.string();
    return fitCalibrationSphere(readMask(m, w, h), w, h, camera, maskSource);
  }
  maskSource = "the sphere detected in " + folder.string();
  return fitCalibrationSphere(detectSphereMask(images), w, h, camera, maskSource);
}

}  // namespace

std::vector<std::string> listImageFolder(const fs::path& folder) {
  if (!paths::isFolder(folder)) throw InputError(folder.string() + ": not a folder");
  if (paths::exists(folder / "filenames.txt"))
    return parseFileList(readTextFile(folder / "filenames.txt"), (folder / "filenames.txt").string());
  std::vector<std::string> names;
  for (const fs::path& p : paths::listFolder(folder)) {
    if (!paths::readProblem(p).empty()) continue;  // folders, FIFOs, devices: not images
    std::string ext = p.extension().string(), name = p.filename().string();
    std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char ch) { return std::tolower(ch); });
    static const char* kImages[] = {".png", ".tif", ".tiff", ".exr", ".pgm", ".ppm", ".jpg", ".jpeg"};
    if (std::find(std::begin(kImages), std::end(kImages), ext) == std::end(kImages) || name.rfind("mask", 0) == 0) continue;
    names.push_back(name);
  }
  if (names.empty()) throw InputError(folder.string() + ": no images (.png, .tif, .exr, .pgm, .jpg; mask* excluded)");
  return names;
}

bool CalibrationSphere::normalAt(double c, double r, V3& n, V3& v) const {
  if (!camera.perspective()) {
    const double dx = (c - col) / radius, dy = (row - r) / radius, q = 1 - dx * dx - dy * dy;
    if (q < 0) return false;
    n = {dx, dy, std::sqrt(q)}, v = {0, 0, 1};
    return true;
  }
  const V3 d = camera.ray(c, r);
  const double b = dot(d, centre), disc = b * b - (dot(centre, centre) - 1);
  if (disc < 0) return false;
  const double t = b - std::sqrt(disc);
  n = {t * d[0] - centre[0], t * d[1] - centre[1], t * d[2] - centre[2]};
  v = {-d[0], -d[1], -d[2]};
  return true;
}

CalibrationSphere fitCalibrationSphere(const std::vector<uint8_t>& mask, int w, int h, const Camera& camera,
                                       const std::string& source) {
  CalibrationSphere s;
  s.width = w, s.height = h, s.camera = camera.resolved(w, h);
  int size = 0;
  s.mask = largestBlobFilled(mask, w, h, size);
  if (size < 50) throw InputError(source + ": no sphere in the mask (largest blob " + std::to_string(size) + " pixels, 50 needed)");
  std::vector<std::array<double, 2>> pts;  // outline points (col, row)
  for (int r = 0; r < h; ++r)
    for (int c = 0; c < w; ++c) {
      if (!s.mask[r * w + c]) continue;
      const int nb[4][2] = {{0, 1}, {0, -1}, {1, 0}, {-1, 0}};
      for (const auto& d : nb) {
        const int qr = r + d[0], qc = c + d[1];
        if (qr < 0 || qr >= h || qc < 0 || qc >= w || s.mask[qr * w + qc]) continue;  // the image border is no outline
        pts.push_back({c + 0.5 * d[1], r + 0.5 * d[0]});
      }
    }
  s.outlinePoints = pts.size();
  double a[3][3] = {}, b[3] = {}, x[3];
  double se = 0;
  if (!s.camera.perspective()) {
    // Kasa: x^2 + y^2 + D x + E y + F = 0, least squares in (D, E, F).
    for (const auto& p : pts) {
      const double row[3] = {p[0], p[1], 1}, rhs = -(p[0] * p[0] + p[1] * p[1]);
      for (int i = 0; i < 3; ++i) {
        for (int j = 0; j < 3; ++j) a[i][j] += row[i] * row[j];
        b[i] += row[i] * rhs;
      }
    }
    const bool ok = pts.size() >= 20 && solve3(a, b, x);
    s.col = -x[0] / 2, s.row = -x[1] / 2;
    const double r2 = s.col * s.col + s.row * s.row - x[2];
    if (!ok || !(r2 > 0)) throw InputError(source + ": the sphere's outline cannot be fitted (" + std::to_string(pts.size()) + " outline points)");
    s.radius = std::sqrt(r2);
    for (const auto& p : pts) se += std::pow(std::hypot(p[0] - s.col, p[1] - s.row) - s.radius, 2);
  } else {
    // The tangent cone: m . r_i = 1 for the outline rays r_i.
    for (const auto& p : pts) {
      const V3 r = s.camera.ray(p[0], p[1]);
      for (int i = 0; i < 3; ++i) {
        for (int j = 0; j < 3; ++j) a[i][j] += r[i] * r[j];
        b[i] += r[i];
      }
    }
    const bool ok = pts.size() >= 20 && solve3(a, b, x);
    const double len = std::sqrt(x[0] * x[0] + x[1] * x[1] + x[2] * x[2]);
    if (!ok || !(len > 1) || !(x[2] < 0)) throw InputError(source + ": the sphere's outline cannot be fitted as a cone");
    const V3 c = {x[0] / len, x[1] / len, x[2] / len};
    const double half = std::acos(1 / len), dist = 1 / std::sin(half);
    s.centre = {dist * c[0], dist * c[1], dist * c[2]};
    s.radius = s.camera.focal * std::tan(half);  // outline radius in pixels (on the axis)
    const V3 proj = {c[0] / -c[2] * s.camera.focal, c[1] / -c[2] * s.camera.focal, 0};
    s.col = s.camera.cx + proj[0], s.row = s.camera.cy - proj[1];
    for (const auto& p : pts) se += std::pow((angleDeg(s.camera.ray(p[0], p[1]), c) * M_PI / 180 - half) * s.camera.focal, 2);
  }
  s.residualPx = std::sqrt(se / pts.size());
  if (s.residualPx > 1.5)
    throw InputError(source + ": the outline is not a sphere's (RMS " + fmt(s.residualPx) + " px from the fitted " +
                     (s.camera.perspective() ? "cone" : "circle") + " over " + std::to_string(pts.size()) +
                     " outline points): the mask must hold the sphere alone, wholly in view");
  return s;
}

std::vector<uint8_t> detectSphereMask(const std::vector<FloatImage>& images) {
  const size_t plane = static_cast<size_t>(images.front().width) * images.front().height;
  std::vector<float> mx(plane, 0.0f);
  for (const auto& im : images) {
    const auto g = greyOf(im);
    for (size_t p = 0; p < plane; ++p) mx[p] = std::max(mx[p], g[p]);
  }
  // Otsu's threshold on a 256-bin histogram of the maximum image up to its 99th percentile (the
  // mirror's highlights, bright and rare, would otherwise be the class Otsu separates).
  std::vector<float> sorted(mx);
  std::nth_element(sorted.begin(), sorted.begin() + static_cast<long>(0.99 * (plane - 1)), sorted.end());
  const float top = sorted[static_cast<size_t>(0.99 * (plane - 1))];
  std::vector<uint8_t> m(plane, 0);
  if (!(top > 0)) return m;
  std::vector<double> hist(256, 0.0);
  auto bin = [&](float v) { return std::min(255, static_cast<int>(v / top * 255)); };
  for (const float v : mx) hist[bin(v)] += 1;
  double total = 0, sumAll = 0;
  for (int i = 0; i < 256; ++i) total += hist[i], sumAll += i * hist[i];
  double w0 = 0, sum0 = 0, best = -1;
  int threshold = 0;
  for (int t = 0; t < 255; ++t) {
    w0 += hist[t], sum0 += t * hist[t];
    const double w1 = total - w0;
    if (w0 == 0 || w1 == 0) continue;
    const double between = w0 * w1 * std::pow(sum0 / w0 - (sumAll - sum0) / w1, 2);
    if (between > best) best = between, threshold = t;
  }
  for (size_t p = 0; p < plane; ++p) m[p] = bin(mx[p]) > threshold;
  return m;
}

Highlight locateHighlight(const FloatImage& image, const CalibrationSphere& sphere, const std::string& source) {
  const int w = image.width, h = image.height;
  const auto g = greyOf(image);
  std::vector<float> inside;
  size_t peakAt = 0;
  for (size_t p = 0; p < g.size(); ++p)
    if (sphere.mask[p]) {
      inside.push_back(g[p]);
      if (!sphere.mask[peakAt] || g[p] > g[peakAt]) peakAt = p;
    }
  Highlight hl;
  std::nth_element(inside.begin(), inside.begin() + inside.size() / 2, inside.end());
  hl.background = inside[inside.size() / 2], hl.peak = g[peakAt];
  if (hl.peak - hl.background < 0.1)
    throw InputError(source + ": no highlight on the mirror sphere (brightest " + fmt(hl.peak, 3) + ", median " +
                     fmt(hl.background, 3) + " of full scale): the light must be in the sphere's view and the highlight bright");
  const double t = hl.background + 0.5 * (hl.peak - hl.background);
  std::vector<uint8_t> above(g.size(), 0);
  for (size_t p = 0; p < g.size(); ++p) above[p] = sphere.mask[p] && g[p] > t;
  std::vector<int> sizes;
  const auto label = blobs(above, w, h, sizes);
  const int main = label[peakAt];
  std::vector<double> blobPeak(sizes.size(), 0.0);
  std::vector<size_t> blobPeakAt(sizes.size(), 0);
  for (size_t p = 0; p < g.size(); ++p)
    if (label[p] >= 0 && g[p] > blobPeak[label[p]]) blobPeak[label[p]] = g[p], blobPeakAt[label[p]] = p;
  std::string others;
  int count = 1;
  for (size_t b = 0; b < sizes.size(); ++b)
    if (static_cast<int>(b) != main && (sizes[b] >= 2 || blobPeak[b] > hl.background + 0.75 * (hl.peak - hl.background)))
      ++count, others += " " + at(blobPeakAt[b] % w, blobPeakAt[b] / w);
  if (count > 1)
    throw InputError(source + ": " + std::to_string(count) + " highlights on the mirror sphere (brightest at " +
                     at(peakAt % w, peakAt / w) + ", others at" + others + "): one light per image is needed");
  double sw = 0, sc = 0, sr = 0, scc = 0, srr = 0, scr = 0;
  int sphereArea = 0;
  for (size_t p = 0; p < g.size(); ++p) sphereArea += sphere.mask[p];
  for (size_t p = 0; p < g.size(); ++p) {
    if (label[p] != main) continue;
    const int r = static_cast<int>(p / w), c = static_cast<int>(p % w);
    if (outlinePixel(sphere.mask, w, h, r, c))
      throw InputError(source + ": the highlight touches the sphere's outline at " + at(c, r) +
                       ": the light is (nearly) behind the sphere, or the mask is smaller than the sphere");
    ++hl.pixels;
    hl.saturated += g[p] >= 0.998f;
    const double wt = g[p] - t;
    hl.samples.push_back({static_cast<double>(c), static_cast<double>(r), wt});
    sw += wt, sc += wt * c, sr += wt * r, scc += wt * c * c, srr += wt * r * r, scr += wt * c * r;
  }
  if (hl.pixels > 0.05 * sphereArea)
    throw InputError(source + ": the highlight is too large to localise (" + std::to_string(hl.pixels) + " pixels, " +
                     fmt(100.0 * hl.pixels / sphereArea, 1) + " % of the sphere): overexposed, or not a mirror sphere");
  hl.col = sc / sw, hl.row = sr / sw;
  if (hl.pixels < 3)
    hl.warnings.push_back(source + ": a highlight of " + std::to_string(hl.pixels) +
                          " pixel(s): localised to about half a pixel only (a larger sphere or light helps)");
  // Elongation from the weighted second moments.
  const double vc = scc / sw - hl.col * hl.col, vr = srr / sw - hl.row * hl.row, vcr = scr / sw - hl.col * hl.row;
  const double mean = 0.5 * (vc + vr), dev = std::sqrt(0.25 * (vc - vr) * (vc - vr) + vcr * vcr);
  if (hl.pixels >= 10 && mean - dev > 0 && std::sqrt((mean + dev) / (mean - dev)) > 3)
    hl.warnings.push_back(source + ": an elongated highlight (axes " + fmt(std::sqrt((mean + dev) / (mean - dev)), 1) +
                          ":1): a flare, a moving or an extended light biases its centre");
  return hl;
}

LightCalibration calibrateLights(const CalibrationInput& in) {
  LightCalibration cal;
  const auto chromeNames = listImageFolder(in.chromeFolder);
  const auto chrome = readImages(in.chromeFolder, chromeNames);
  std::string chromeMask;
  cal.chrome = sphereOf(in.chromeFolder, in.chromeMask, chrome, in.camera, chromeMask);
  auto reflect = [&](double c, double r, V3& l) {
    V3 n, v;
    if (!cal.chrome.normalAt(c, r, n, v)) return false;
    const double nv = dot(n, v);
    for (int k = 0; k < 3; ++k) l[k] = 2 * nv * n[k] - v[k];
    return true;
  };
  for (size_t j = 0; j < chrome.size(); ++j) {
    const std::string src = (in.chromeFolder / chromeNames[j]).string();
    CalibratedLight L;
    L.chromeImage = chromeNames[j];
    L.highlight = locateHighlight(chrome[j], cal.chrome, src);
    V3 sum{};
    for (const auto& [c, r, wt] : L.highlight.samples) {
      V3 l;
      if (!reflect(c, r, l))
        throw InputError(src + ": the highlight at " + at(c, r) + " is outside the sphere fitted to " + chromeMask);
      for (int k = 0; k < 3; ++k) sum[k] += wt * l[k];
    }
    const double len = std::sqrt(dot(sum, sum));
    for (int k = 0; k < 3; ++k) L.direction[k] = sum[k] / len;
    if (L.direction[2] <= 0.01)
      throw InputError(src + ": the light reflected at " + at(L.highlight.col, L.highlight.row) +
                       " is behind the object's plane (z " + fmt(L.direction[2], 3) + "); clps needs lights in front");
    // Uncertainty: the direction's change for a shift of 0.5 / sqrt(pixels) px along each axis.
    const double sigma = 0.5 / std::sqrt(std::max(1, L.highlight.pixels));
    V3 lc, lr;
    const bool okc = reflect(L.highlight.col + sigma, L.highlight.row, lc), okr = reflect(L.highlight.col, L.highlight.row + sigma, lr);
    L.uncertaintyDeg = okc && okr ? std::hypot(angleDeg(lc, L.direction), angleDeg(lr, L.direction)) : 90.0;
    for (const auto& wmsg : L.highlight.warnings) cal.warnings.push_back(wmsg);
    cal.lights.push_back(L);
  }
  if (in.matteFolder.empty()) return cal;

  cal.hasMatte = true;
  const auto matteNames = listImageFolder(in.matteFolder);
  if (matteNames.size() != chromeNames.size())
    throw InputError(in.matteFolder.string() + ": " + std::to_string(matteNames.size()) + " images, but " +
                     in.chromeFolder.string() + " has " + std::to_string(chromeNames.size()) + " (one per light in both)");
  const auto matte = readImages(in.matteFolder, matteNames);
  // Both spheres are seen by the same camera: another size is another camera, or a crop.
  if (matte.front().width != chrome.front().width || matte.front().height != chrome.front().height)
    throw InputError((in.matteFolder / matteNames.front()).string() + ": " + std::to_string(matte.front().width) + " x " +
                     std::to_string(matte.front().height) + ", but the chrome image " +
                     (in.chromeFolder / chromeNames.front()).string() + " is " + std::to_string(chrome.front().width) +
                     " x " + std::to_string(chrome.front().height) + " (both spheres must be taken by the same camera)");
  std::string matteMask;
  cal.matte = sphereOf(in.matteFolder, in.matteMask, matte, in.camera, matteMask);
  const int w = matte.front().width, h = matte.front().height;
  // The matte sphere's normals where it faces the camera (the rim is left out).
  std::vector<std::pair<size_t, V3>> px;
  for (int r = 0; r < h; ++r)
    for (int c = 0; c < w; ++c) {
      V3 n, v;
      if (cal.matte.mask[r * w + c] && !outlinePixel(cal.matte.mask, w, h, r, c) && cal.matte.normalAt(c, r, n, v) && dot(n, v) >= 0.3)
        px.push_back({static_cast<size_t>(r) * w + c, n});
    }
  double total = 0;
  for (size_t j = 0; j < matte.size(); ++j) {
    auto& L = cal.lights[j];
    L.matteImage = matteNames[j];
    const FloatImage& im = matte[j];
    double num[3] = {}, den[3] = {}, se = 0, sv = 0;
    size_t used[3] = {};
    for (int ch = 0; ch < 3; ++ch) {
      const int src = im.channels == 3 ? ch : 0;
      for (const auto& [p, n] : px) {
        const double cosine = dot(n, L.direction), value = im.data[p * im.channels + src];
        if (cosine < 0.1 || value >= 0.998) continue;
        num[ch] += value * cosine, den[ch] += cosine * cosine, ++used[ch];
      }
      if (used[ch] < 20)
        throw InputError((in.matteFolder / matteNames[j]).string() + ": only " + std::to_string(used[ch]) +
                         " lit, unsaturated pixels on the matte sphere (20 needed): underexposed sphere or the light behind it?");
      L.intensity[ch] = num[ch] / den[ch];
      // A black channel would make lights.txt's intensity 0 (or, all black, NaN after scaling):
      // every image divided by it. Half an 8-bit level on the lit side is the least estimated.
      if (!(L.intensity[ch] >= kMinMatteIntensity))
        throw InputError((in.matteFolder / matteNames[j]).string() + ": the matte sphere is black in the " +
                         (im.channels == 3 ? std::string("RGB").substr(ch, 1) + " channel" : std::string("image")) +
                         " (intensity " + fmt(L.intensity[ch], 5) + " of full scale, at least " + fmt(kMinMatteIntensity, 5) +
                         " needed): the light is off or the image underexposed, so its intensity cannot be estimated");
      for (const auto& [p, n] : px) {
        const double cosine = dot(n, L.direction), value = im.data[p * im.channels + src];
        if (cosine < 0.1 || value >= 0.998) continue;
        se += std::pow(value - L.intensity[ch] * cosine, 2), sv += value;
      }
      total += L.intensity[ch];
    }
    L.mattePixels = used[0];
    L.matteResidual = std::sqrt(se / (used[0] + used[1] + used[2])) / (sv / (used[0] + used[1] + used[2]));
    if (L.matteResidual > 0.1)
      cal.warnings.push_back((in.matteFolder / matteNames[j]).string() + ": the Lambertian fit leaves " +
                             fmt(100 * L.matteResidual, 1) + " % RMS: not a matte sphere, or ambient light");
  }
  const double mean = total / (3.0 * cal.lights.size());
  for (auto& L : cal.lights)
    for (double& v : L.intensity) v /= mean;
  return cal;
}

std::string genericLightsText(const LightCalibration& cal, const std::vector<std::string>& names, const std::string& fileName) {
  if (names.size() != cal.lights.size())
    throw InputError(fileName + ": " + std::to_string(names.size()) + " image names for " + std::to_string(cal.lights.size()) + " lights");
  // lights.txt separates its fields by white space and skips lines starting with '#': a name
  // that holds either would not read back as written.
  for (const auto& n : names)
    if (n.empty() || n[0] == '#' ||
        std::any_of(n.begin(), n.end(), [](unsigned char c) { return std::isspace(c) || c < 0x20 || c == 0x7f; }))
      throw InputError(fileName + ": the image name '" + n +
                       "' holds white space, a control character or a leading '#', which the lights file cannot hold; "
                       "rename the image");
  std::string out = "# clps-calibrate: <image> <lx> <ly> <lz> <r> <g> <b> (docs/inputs.md; directions from the mirror sphere";
  out += cal.hasMatte ? ", intensities from the matte sphere, mean 1)\n" : ", intensities 1: no matte sphere given)\n";
  char line[256];
  for (size_t j = 0; j < names.size(); ++j) {
    const auto& L = cal.lights[j];
    std::snprintf(line, sizeof line, " %.6f %.6f %.6f %.6f %.6f %.6f\n", L.direction[0], L.direction[1], L.direction[2],
                  L.intensity[0], L.intensity[1], L.intensity[2]);
    out += names[j] + line;  // a name of any length (a fixed buffer would cut it)
  }
  return out;
}

nlohmann::json calibrationJson(const LightCalibration& cal) {
  auto sphere = [](const CalibrationSphere& s) {
    nlohmann::json j = {{"centre_px", {s.col, s.row}}, {"radius_px", s.radius}, {"outline_residual_px", s.residualPx},
                        {"outline_points", s.outlinePoints}};
    if (s.camera.perspective()) j["centre_3d_unit_radius"] = s.centre;
    return j;
  };
  nlohmann::json j;
  j["camera"] = cal.chrome.camera.perspective()
                    ? nlohmann::json{{"model", "perspective"}, {"focal_px", cal.chrome.camera.focal},
                                     {"principal_point", {cal.chrome.camera.cx, cal.chrome.camera.cy}}}
                    : nlohmann::json{{"model", "orthographic"}};
  j["chrome_sphere"] = sphere(cal.chrome);
  if (cal.hasMatte) j["matte_sphere"] = sphere(cal.matte);
  j["lights"] = nlohmann::json::array();
  for (const auto& L : cal.lights) {
    nlohmann::json l = {{"chrome_image", L.chromeImage},
                        {"direction", L.direction},
                        {"intensity", L.intensity},
                        {"highlight", {{"column", L.highlight.col}, {"row", L.highlight.row}, {"pixels", L.highlight.pixels},
                                       {"saturated_pixels", L.highlight.saturated}, {"peak", L.highlight.peak}}},
                        {"uncertainty_deg", L.uncertaintyDeg}};
    if (cal.hasMatte) l["matte_image"] = L.matteImage, l["matte_residual"] = L.matteResidual, l["matte_pixels"] = L.mattePixels;
    j["lights"].push_back(l);
  }
  j["warnings"] = cal.warnings;
  return j;
}

}  // namespace clps::ps
