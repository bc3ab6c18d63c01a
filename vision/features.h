// Tracker features on a cell grid: Felzenszwalb HOG (31 channels: 18 signed and 9 unsigned
// orientations and 4 texture energies) and Color Names (van de Weijer's w2crs table, reduced).
#pragma once

#include <opencv2/core.hpp>
#include <string>
#include <vector>

namespace camsonar {

constexpr int kFhogChannels = 31;
constexpr int kColorNameDims = 10;

// Felzenszwalb HOG of a CV_8UC3 patch whose sides are multiples of `cell`: one CV_32F map per
// channel, (rows / cell) x (cols / cell). Gradients by centred differences, per pixel the colour
// channel of largest magnitude; orientation interpolated linearly between the two nearest of 18
// signed bins; each cell normalised by its four 2x2-cell blocks, truncated at 0.2.
std::vector<cv::Mat> ComputeFhog(const cv::Mat& bgr, int cell);

// The 32768 x 10 w2crs table, extracted from the installed OpenCV contrib library at build time
// (checksum verified there) and loaded on first use. Throws std::runtime_error if missing.
const float* ColorNamesTable();

// Where the table is read from: the first of these that exists with the table's size (1310720
// bytes): $CAMSONAR_COLOR_NAMES; share/camsonar/color_names_w2crs.bin beside the running
// executable's bin/ (an installed or relocated tree); the install prefix's share/camsonar; the
// build tree's generated/ (found by a binary run from its build folder). Empty when none is.
std::string FindColorNamesTable();
// The same search's candidates, in order, for the error message.
std::vector<std::string> ColorNamesTableCandidates();
inline int ColorNamesRow(int r, int g, int b) { return (r >> 3) + 32 * (g >> 3) + 1024 * (b >> 3); }

// Per cell, the mean over its pixels of each of the 10 Color Names dimensions: 10 CV_32F maps.
std::vector<cv::Mat> ComputeColorNames(const cv::Mat& bgr, int cell);

// The 10 Color Names maps reduced to D: mapped by `projection` (10 x D, CV_32F), or, when it is
// empty, the first 2 of them, as the paper.
std::vector<cv::Mat> ReduceColorNames(const std::vector<cv::Mat>& names, const cv::Mat& projection);

}  // namespace camsonar
