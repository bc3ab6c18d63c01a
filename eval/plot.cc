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
  // Enough decimals that the ticks, a fifth of the range apart, read differently.
  const int decimals =
      std::clamp(static_cast<int>(std::ceil(-std::log10(std::max((y1 - y0) / 5, 1e-9)))) + 1, 2, 6);
  for (int i = 0; i <= 5; ++i) {  // grid and tick labels
    const double yv = y0 + (y1 - y0) * i / 5, tv = t0 + (t1 - t0) * i / 5;
    cv::line(img, {left, Px(Y(yv))}, {width - right, Px(Y(yv))}, grid);
    cv::line(img, {Px(X(tv)), top}, {Px(X(tv)), height - bottom}, grid);
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.*f", decimals, yv);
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

cv::Mat BoxPlotPanel(const std::string& title, const std::string& y_label,
                     const std::vector<BoxGroup>& groups, int width, int height) {
  cv::Mat img(height, width, CV_8UC3, cv::Scalar(255, 255, 255));
  const int left = 80, right = 20, top = 30, bottom = 40;
  double y0 = 1e300, y1 = -1e300;
  size_t boxes = 0;
  for (const BoxGroup& g : groups) {
    boxes = std::max(boxes, g.boxes.size());
    for (const Box& b : g.boxes)
      for (double v : b.values)
        if (std::isfinite(v)) y0 = std::min(y0, v), y1 = std::max(y1, v);
  }
  if (!(y1 >= y0)) y0 = 0, y1 = 1;
  y0 = std::min(0.0, y0);
  if (!(y1 > y0)) y1 = y0 + 1;
  y1 += 0.08 * (y1 - y0);
  auto Y = [&](double y) { return top + (y1 - y) / (y1 - y0) * (height - top - bottom); };
  const cv::Scalar grid(225, 225, 225), ink(40, 40, 40);
  for (int i = 0; i <= 5; ++i) {
    const double yv = y0 + (y1 - y0) * i / 5;
    cv::line(img, {left, Px(Y(yv))}, {width - right, Px(Y(yv))}, grid);
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.3f", yv);
    cv::putText(img, buf, {5, Px(Y(yv)) + 4}, cv::FONT_HERSHEY_SIMPLEX, 0.4, ink);
  }
  cv::rectangle(img, {left, top}, {width - right, height - bottom}, ink);
  const double group_w =
      groups.empty() ? 1 : static_cast<double>(width - left - right) / groups.size();
  const double box_w = group_w / (std::max<size_t>(boxes, 1) + 1);
  for (size_t gi = 0; gi < groups.size(); ++gi) {
    const BoxGroup& g = groups[gi];
    const double gx = left + gi * group_w;
    cv::putText(img, g.label, {Px(gx + group_w / 2 - 4 * g.label.size()), height - bottom + 18},
                cv::FONT_HERSHEY_SIMPLEX, 0.45, ink);
    for (size_t bi = 0; bi < g.boxes.size(); ++bi) {
      std::vector<double> v;
      for (double x : g.boxes[bi].values)
        if (std::isfinite(x)) v.push_back(x);
      if (v.empty()) continue;
      std::sort(v.begin(), v.end());
      auto q = [&](double p) {  // linear interpolation between order statistics
        const double at = p * (v.size() - 1);
        const size_t i = static_cast<size_t>(at);
        return i + 1 < v.size() ? v[i] + (at - i) * (v[i + 1] - v[i]) : v[i];
      };
      const double cx = gx + (bi + 1) * box_w, hw = 0.35 * box_w;
      const cv::Scalar c = g.boxes[bi].colour;
      cv::line(img, {Px(cx), Px(Y(v.front()))}, {Px(cx), Px(Y(v.back()))}, c);
      cv::rectangle(img, {Px(cx - hw), Px(Y(q(0.75)))}, {Px(cx + hw), Px(Y(q(0.25)))},
                    0.3 * c + 0.7 * cv::Scalar(255, 255, 255), cv::FILLED);
      cv::rectangle(img, {Px(cx - hw), Px(Y(q(0.75)))}, {Px(cx + hw), Px(Y(q(0.25)))}, c);
      cv::line(img, {Px(cx - hw), Px(Y(q(0.5)))}, {Px(cx + hw), Px(Y(q(0.5)))}, c, 2);
      if (v.size() <= 20)
        for (double x : v) cv::circle(img, {Px(cx), Px(Y(x))}, 2, c, cv::FILLED);
    }
  }
  int legend_x = left + 10;
  if (!groups.empty())
    for (const Box& b : groups.front().boxes) {
      cv::rectangle(img, {legend_x, top + 6}, {legend_x + 14, top + 16}, b.colour, cv::FILLED);
      cv::putText(img, b.label, {legend_x + 20, top + 16}, cv::FONT_HERSHEY_SIMPLEX, 0.45, ink);
      legend_x += 40 + 9 * static_cast<int>(b.label.size());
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
