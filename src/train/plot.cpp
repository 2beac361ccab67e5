// The training curves as a PNG: loss (log scale, left) and validation error (degrees, right)
// against the step, drawn with OpenCV's primitives so no plotting stack is needed.
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>

#include "clps/runtime/error.hpp"
#include "clps/train/trainer.hpp"
#include "clps/util/atomic_file.hpp"

namespace clps::train {
namespace {

struct Panel {
  cv::Rect area;
  double x0, x1, y0, y1;
  bool logY;
  cv::Point at(double x, double y) const {
    const double fy = logY ? (std::log10(y) - std::log10(y0)) / (std::log10(y1) - std::log10(y0)) : (y - y0) / (y1 - y0);
    const double fx = (x - x0) / std::max(1e-12, x1 - x0);
    return {area.x + static_cast<int>(fx * area.width), area.y + area.height - static_cast<int>(fy * area.height)};
  }
};

void frame(cv::Mat& img, const Panel& p, const std::string& title, const std::string& yLow, const std::string& yHigh,
           double xMax) {
  cv::rectangle(img, p.area, cv::Scalar(0, 0, 0), 1);
  cv::putText(img, title, {p.area.x, p.area.y - 8}, cv::FONT_HERSHEY_SIMPLEX, 0.5, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
  cv::putText(img, yHigh, {p.area.x - 70, p.area.y + 12}, cv::FONT_HERSHEY_SIMPLEX, 0.4, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
  cv::putText(img, yLow, {p.area.x - 70, p.area.y + p.area.height}, cv::FONT_HERSHEY_SIMPLEX, 0.4, cv::Scalar(0, 0, 0), 1,
              cv::LINE_AA);
  cv::putText(img, "0", {p.area.x, p.area.y + p.area.height + 16}, cv::FONT_HERSHEY_SIMPLEX, 0.4, cv::Scalar(0, 0, 0), 1,
              cv::LINE_AA);
  cv::putText(img, "step " + std::to_string(static_cast<long long>(xMax)),
              {p.area.x + p.area.width - 90, p.area.y + p.area.height + 16}, cv::FONT_HERSHEY_SIMPLEX, 0.4,
              cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
}

std::string fmt(double v, int prec = 3) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.*g", prec, v);
  return buf;
}

}  // namespace

void plotCurves(const std::filesystem::path& png, const std::vector<std::pair<int64_t, double>>& loss,
                const std::vector<ValidationPoint>& validation) {
  cv::Mat img(420, 1000, CV_8UC3, cv::Scalar(255, 255, 255));
  double xMax = 1;
  for (const auto& p : loss) xMax = std::max(xMax, double(p.first));
  for (const auto& v : validation) xMax = std::max(xMax, double(v.step));

  double lo = 1e30, hi = 1e-30;
  for (const auto& p : loss)
    if (p.second > 0) lo = std::min(lo, p.second), hi = std::max(hi, p.second);
  if (lo > hi) lo = 1e-3, hi = 1;
  if (hi / lo < 10) lo = hi / 10;
  const Panel lp{{80, 40, 400, 320}, 0, xMax, lo, hi, true};
  frame(img, lp, "training loss (heat-map MSE, log scale)", fmt(lo), fmt(hi), xMax);
  for (size_t i = 1; i < loss.size(); ++i)
    if (loss[i - 1].second > 0 && loss[i].second > 0)
      cv::line(img, lp.at(loss[i - 1].first, loss[i - 1].second), lp.at(loss[i].first, loss[i].second),
               cv::Scalar(180, 90, 20), 1, cv::LINE_AA);

  double vhi = 1;
  for (const auto& v : validation) vhi = std::max(vhi, v.meanAngularError);
  const Panel vp{{580, 40, 400, 320}, 0, xMax, 0, vhi * 1.05, false};
  frame(img, vp, "validation mean angular error (degrees)", "0", fmt(vhi * 1.05), xMax);
  for (size_t i = 0; i < validation.size(); ++i) {
    const cv::Point p = vp.at(validation[i].step, validation[i].meanAngularError);
    cv::circle(img, p, 3, cv::Scalar(30, 30, 200), cv::FILLED, cv::LINE_AA);
    if (i > 0)
      cv::line(img, vp.at(validation[i - 1].step, validation[i - 1].meanAngularError), p, cv::Scalar(30, 30, 200), 1,
               cv::LINE_AA);
  }
  if (!validation.empty())
    cv::putText(img, "last: " + fmt(validation.back().meanAngularError, 4) + " deg", {vp.area.x + 10, vp.area.y + 20},
                cv::FONT_HERSHEY_SIMPLEX, 0.5, cv::Scalar(30, 30, 200), 1, cv::LINE_AA);
  writeFileAtomically(png, [&](const std::filesystem::path& tmp) {
    if (!cv::imwrite(tmp.string(), img)) throw clps::Error("cannot write " + png.string());
  });
}

}  // namespace clps::train
