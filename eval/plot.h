// Plots drawn with OpenCV, for a person to look at: time series with optional +-2 sigma bands.
#pragma once

#include <opencv2/core.hpp>
#include <string>
#include <vector>

namespace camsonar {

struct Series {
  std::string label;
  cv::Scalar colour;
  std::vector<double> t, y;
  std::vector<double> sigma;  // optional: a +-2 sigma band around y
};

// One panel: several series over a shared time axis, with a title and a y-axis label.
// `x_format` prints the x-axis ticks (printf, one double).
cv::Mat PlotPanel(const std::string& title, const std::string& y_label,
                  const std::vector<Series>& series, int width = 1200, int height = 300,
                  const char* x_format = "%.0f s");

// Box plots: groups side by side (e.g. one per sensor set), a box per series in each (median,
// quartiles, whiskers to the extremes; a mark per value when there are few).
struct Box {
  std::string label;
  cv::Scalar colour;
  std::vector<double> values;
};
struct BoxGroup {
  std::string label;
  std::vector<Box> boxes;
};
cv::Mat BoxPlotPanel(const std::string& title, const std::string& y_label,
                     const std::vector<BoxGroup>& groups, int width = 1200, int height = 300);

// Panels stacked vertically, written as PNG (atomically).
void WritePanels(const std::vector<cv::Mat>& panels, const std::string& path);

}  // namespace camsonar
