#include "eval/plot.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "io/input_error.h"
#include "io/output_guard.h"

namespace camsonar {
namespace {

// A plot coordinate as a pixel: NaN or one far off the canvas (times of 1e308) clamped, never
// converted to int out of range.
int Px(double v) { return std::isfinite(v) ? static_cast<int>(std::clamp(v, -1e5, 1e5)) : -1; }

}  // namespace

cv::Mat PlotPanel(const std::string& title, const std::string& y_label,
                  const std::vector<Series>& series, int width, int height, const char* x_format) {
  cv::Mat img(height, width, CV_8UC3, cv::Scalar(255, 255, 255));
  const int left = 80, right = 20, top = 30, bottom = 40;
  double t0 = 1e300, t1 = -1e300, y0 = 1e300, y1 = -1e300;
  for (const Series& s : series) {
    for (size_t i = 0; i < s.t.size(); ++i) {
      if (!std::isfinite(s.y[i])) continue;
      const double band = s.sigma.empty() ? 0 : 2 * s.sigma[i];
      t0 = std::min(t0, s.t[i]);
      t1 = std::max(t1, s.t[i]);
      y0 = std::min(y0, s.y[i] - band);
      y1 = std::max(y1, s.y[i] + band);
    }
  }
  if (!(t1 > t0) || !std::isfinite(t1 - t0)) t1 = t0 + 1;
  if (!(y1 > y0) || !std::isfinite(y1 - y0)) y1 = y0 + 1;
  const double pad = 0.05 * (y1 - y0);
  y0 -= pad;
  y1 += pad;
  auto X = [&](double t) { return left + (t - t0) / (t1 - t0) * (width - left - right); };
  auto Y = [&](double y) { return top + (y1 - y) / (y1 - y0) * (height - top - bottom); };
  const cv::Scalar grid(225, 225, 225), ink(40, 40, 40);
  for (int i = 0; i <= 5; ++i) {  // grid and tick labels
    const double yv = y0 + (y1 - y0) * i / 5, tv = t0 + (t1 - t0) * i / 5;
    cv::line(img, {left, Px(Y(yv))}, {width - right, Px(Y(yv))}, grid);
    cv::line(img, {Px(X(tv)), top}, {Px(X(tv)), height - bottom}, grid);
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.2f", yv);
    cv::putText(img, buf, {5, Px(Y(yv)) + 4}, cv::FONT_HERSHEY_SIMPLEX, 0.4, ink);
    std::snprintf(buf, sizeof buf, x_format, tv);
    cv::putText(img, buf, {Px(X(tv)) - 15, height - bottom + 18}, cv::FONT_HERSHEY_SIMPLEX, 0.4,
                ink);
  }
  cv::rectangle(img, {left, top}, {width - right, height - bottom}, ink);
  for (const Series& s : series) {  // bands first, then lines
    if (s.sigma.empty()) continue;
    const cv::Scalar light = 0.25 * s.colour + 0.75 * cv::Scalar(255, 255, 255);
    for (size_t i = 1; i < s.t.size(); ++i) {
      std::vector<cv::Point> quad = {{Px(X(s.t[i - 1])), Px(Y(s.y[i - 1] + 2 * s.sigma[i - 1]))},
                                     {Px(X(s.t[i])), Px(Y(s.y[i] + 2 * s.sigma[i]))},
                                     {Px(X(s.t[i])), Px(Y(s.y[i] - 2 * s.sigma[i]))},
                                     {Px(X(s.t[i - 1])), Px(Y(s.y[i - 1] - 2 * s.sigma[i - 1]))}};
      cv::fillConvexPoly(img, quad, light);
    }
  }
  int legend_x = left + 10;
  for (const Series& s : series) {
    std::vector<cv::Point> pts;
    for (size_t i = 0; i < s.t.size(); ++i) {
      if (std::isfinite(s.y[i])) pts.emplace_back(Px(X(s.t[i])), Px(Y(s.y[i])));
    }
    if (pts.size() > 1) cv::polylines(img, pts, false, s.colour, 1, cv::LINE_AA);
    cv::line(img, {legend_x, top + 12}, {legend_x + 20, top + 12}, s.colour, 2);
    cv::putText(img, s.label, {legend_x + 25, top + 16}, cv::FONT_HERSHEY_SIMPLEX, 0.45, ink);
    legend_x += 40 + 9 * static_cast<int>(s.label.size());
  }
  cv::putText(img, title, {left, 20}, cv::FONT_HERSHEY_SIMPLEX, 0.55, ink, 1, cv::LINE_AA);
  cv::putText(img, y_label, {5, 20}, cv::FONT_HERSHEY_SIMPLEX, 0.45, ink);
  return img;
}

void WritePanels(const std::vector<cv::Mat>& panels, const std::string& path) {
  cv::Mat all;
  cv::vconcat(panels, all);
  const std::string tmp = FreshPathBeside(path, ".png");
  if (!cv::imwrite(tmp, all)) throw InputError(path, 0, "cannot write image");
  std::filesystem::rename(tmp, path);
}

}  // namespace camsonar
