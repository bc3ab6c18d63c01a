#include "vision/features.h"

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <stdexcept>

namespace camsonar {
namespace {

// atan2 to about 1e-3 rad (a fifth-order minimax polynomial on [0, 1]): far finer than the
// 20-degree orientation bins, and several times faster than std::atan2 per pixel.
inline float FastAtan2(float y, float x) {
  const float ax = std::abs(x), ay = std::abs(y);
  const float lo = std::min(ax, ay), hi = std::max(ax, ay);
  const float a = hi > 0 ? lo / hi : 0.0f;
  const float a2 = a * a;
  float r = ((-0.0464964749f * a2 + 0.15931422f) * a2 - 0.327622764f) * a2 * a + a;
  if (ay > ax) r = 1.57079637f - r;
  if (x < 0) r = 3.14159274f - r;
  return y < 0 ? -r : r;
}

}  // namespace

std::vector<cv::Mat> ComputeFhog(const cv::Mat& bgr, int cell) {
  CV_Assert(bgr.type() == CV_8UC3 && bgr.rows % cell == 0 && bgr.cols % cell == 0);
  const int rows = bgr.rows, cols = bgr.cols, hc = rows / cell, wc = cols / cell;
  constexpr int kBins = 18;
  std::vector<float> hist(static_cast<size_t>(hc) * wc * kBins, 0.0f);
  for (int y = 0; y < rows; ++y) {
    const cv::Vec3b* up = bgr.ptr<cv::Vec3b>(std::max(0, y - 1));
    const cv::Vec3b* mid = bgr.ptr<cv::Vec3b>(y);
    const cv::Vec3b* down = bgr.ptr<cv::Vec3b>(std::min(rows - 1, y + 1));
    float* hrow = hist.data() + static_cast<size_t>(y / cell) * wc * kBins;
    for (int x = 0; x < cols; ++x) {
      const cv::Vec3b& l = mid[std::max(0, x - 1)];
      const cv::Vec3b& r = mid[std::min(cols - 1, x + 1)];
      float best = -1, gx = 0, gy = 0;
      for (int c = 0; c < 3; ++c) {
        const float dx = static_cast<float>(r[c]) - l[c],
                    dy = static_cast<float>(down[x][c]) - up[x][c];
        const float m = dx * dx + dy * dy;
        if (m > best) {
          best = m;
          gx = dx;
          gy = dy;
        }
      }
      if (best <= 0) continue;
      const float mag = std::sqrt(best);
      float b = FastAtan2(gy, gx) * (kBins / (2.0f * static_cast<float>(M_PI)));
      if (b < 0) b += kBins;
      const int b0 = static_cast<int>(b) % kBins, b1 = (b0 + 1) % kBins;
      const float w1 = b - std::floor(b);
      float* h = hrow + (x / cell) * kBins;
      h[b0] += mag * (1 - w1);
      h[b1] += mag * w1;
    }
  }
  // Energy of each cell's unsigned histogram.
  std::vector<float> energy(static_cast<size_t>(hc) * wc);
  for (int i = 0; i < hc * wc; ++i) {
    const float* h = hist.data() + static_cast<size_t>(i) * kBins;
    float e = 0;
    for (int o = 0; o < 9; ++o) e += (h[o] + h[o + 9]) * (h[o] + h[o + 9]);
    energy[i] = e;
  }
  auto E = [&](int cy, int cx) {
    cy = std::clamp(cy, 0, hc - 1);
    cx = std::clamp(cx, 0, wc - 1);
    return energy[static_cast<size_t>(cy) * wc + cx];
  };
  std::vector<cv::Mat> out(kFhogChannels);
  for (auto& m : out) m = cv::Mat::zeros(hc, wc, CV_32F);
  constexpr float kEps = 1e-4f, kTrunc = 0.2f;
  for (int cy = 0; cy < hc; ++cy) {
    for (int cx = 0; cx < wc; ++cx) {
      float n[4];
      int k = 0;
      for (int dy : {-1, 0})
        for (int dx : {-1, 0})
          n[k++] = 1.0f / std::sqrt(E(cy + dy, cx + dx) + E(cy + dy, cx + dx + 1) +
                                    E(cy + dy + 1, cx + dx) + E(cy + dy + 1, cx + dx + 1) + kEps);
      const float* h = hist.data() + (static_cast<size_t>(cy) * wc + cx) * kBins;
      float texture[4] = {0, 0, 0, 0};
      for (int o = 0; o < kBins; ++o) {
        float s = 0;
        for (int i = 0; i < 4; ++i) {
          const float v = std::min(h[o] * n[i], kTrunc);
          s += v;
          texture[i] += v;
        }
        out[o].at<float>(cy, cx) = 0.5f * s;
      }
      for (int o = 0; o < 9; ++o) {
        float s = 0;
        for (int i = 0; i < 4; ++i) s += std::min((h[o] + h[o + 9]) * n[i], kTrunc);
        out[kBins + o].at<float>(cy, cx) = 0.5f * s;
      }
      for (int i = 0; i < 4; ++i) out[27 + i].at<float>(cy, cx) = 0.2357f * texture[i];
    }
  }
  return out;
}

std::vector<std::string> ColorNamesTableCandidates() {
  std::vector<std::string> c;
  if (const char* env = std::getenv("CAMSONAR_COLOR_NAMES"); env && *env) c.push_back(env);
  std::error_code ec;
  const std::filesystem::path exe = std::filesystem::read_symlink("/proc/self/exe", ec);
  if (!ec)
    c.push_back(
        (exe.parent_path().parent_path() / "share/camsonar/color_names_w2crs.bin").string());
  c.push_back(CAMSONAR_INSTALLED_CN_TABLE);
  c.push_back(CAMSONAR_CN_TABLE);
  return c;
}

std::string FindColorNamesTable() {
  for (const std::string& p : ColorNamesTableCandidates()) {
    std::error_code ec;
    if (std::filesystem::is_regular_file(p, ec) &&
        std::filesystem::file_size(p, ec) == 32768 * kColorNameDims * sizeof(float))
      return p;
  }
  return "";
}

const float* ColorNamesTable() {
  static std::vector<float> table;
  static std::once_flag once;
  static std::string error;
  std::call_once(once, [] {
    const std::string path = FindColorNamesTable();
    if (path.empty()) {
      error = "Color Names table not found; looked for";
      for (const std::string& p : ColorNamesTableCandidates()) error += " " + p;
      error +=
          " (it is extracted from libopencv_tracking at build time and installed with "
          "camsonar; CAMSONAR_COLOR_NAMES names another copy)";
      return;
    }
    std::ifstream in(path, std::ios::binary);
    std::vector<float> t(32768 * kColorNameDims);
    in.read(reinterpret_cast<char*>(t.data()),
            static_cast<std::streamsize>(t.size() * sizeof(float)));
    if (!in || in.peek() != EOF) {
      error = "Color Names table unreadable: " + path;
      return;
    }
    table = std::move(t);
  });
  if (table.empty()) throw std::runtime_error(error);
  return table.data();
}

std::vector<cv::Mat> ComputeColorNames(const cv::Mat& bgr, int cell) {
  CV_Assert(bgr.type() == CV_8UC3 && bgr.rows % cell == 0 && bgr.cols % cell == 0);
  const float* table = ColorNamesTable();
  const int hc = bgr.rows / cell, wc = bgr.cols / cell;
  // Accumulate interleaved (one 10-vector per cell), split at the end.
  cv::Mat sum = cv::Mat::zeros(hc, wc, CV_32FC(kColorNameDims));
  const float norm = 1.0f / (cell * cell);
  for (int y = 0; y < bgr.rows; ++y) {
    const cv::Vec3b* p = bgr.ptr<cv::Vec3b>(y);
    float* s = sum.ptr<float>(y / cell);
    for (int x = 0; x < bgr.cols; ++x) {
      const float* row =
          table + static_cast<size_t>(ColorNamesRow(p[x][2], p[x][1], p[x][0])) * kColorNameDims;
      float* acc = s + (x / cell) * kColorNameDims;
      for (int d = 0; d < kColorNameDims; ++d) acc[d] += row[d];
    }
  }
  std::vector<cv::Mat> out;
  cv::split(sum * norm, out);
  return out;
}

std::vector<cv::Mat> ReduceColorNames(const std::vector<cv::Mat>& names,
                                      const cv::Mat& projection) {
  CV_Assert(names.size() == static_cast<size_t>(kColorNameDims));
  if (projection.empty()) return {names[0].clone(), names[1].clone()};
  CV_Assert(projection.rows == kColorNameDims && projection.type() == CV_32F);
  std::vector<cv::Mat> out(projection.cols);
  for (int d = 0; d < projection.cols; ++d) {
    out[d] = cv::Mat::zeros(names[0].size(), CV_32F);
    for (int k = 0; k < kColorNameDims; ++k)
      cv::scaleAdd(names[k], projection.at<float>(k, d), out[d], out[d]);
  }
  return out;
}

}  // namespace camsonar
