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
  const float ax = std::fabs(x), ay = std::fabs(y);
  const float lo = std::min(ax, ay), hi = std::max(ax, ay);
  const float a = lo / std::max(hi, 1e-30f);  // 0 when both are
  const float a2 = a * a;
  float r = ((-0.0464964749f * a2 + 0.15931422f) * a2 - 0.327622764f) * a2 * a + a;
  r = ay > ax ? 1.57079637f - r : r;
  r = x < 0 ? 3.14159274f - r : r;
  return y < 0 ? -r : r;
}

}  // namespace

std::vector<cv::Mat> ComputeFhog(const cv::Mat& bgr, int cell) {
  CV_Assert(bgr.type() == CV_8UC3 && bgr.rows % cell == 0 && bgr.cols % cell == 0);
  const int rows = bgr.rows, cols = bgr.cols, hc = rows / cell, wc = cols / cell;
  constexpr int kBins = 18;
  constexpr float kBinsPerRadian = kBins / (2.0f * static_cast<float>(M_PI));
  std::vector<float> hist(static_cast<size_t>(hc) * wc * kBins, 0.0f);
  // Whole-image passes over contiguous memory, which the compiler vectorises (patches are small,
  // 16-128 px wide, so per-row loops would be mostly set-up): centred differences of every
  // colour channel, borders replicated; per pixel the channel of largest gradient (the first of
  // equals), its magnitude and orientation; then the scatter into the cells' histograms.
  const cv::Mat img = bgr.isContinuous() ? bgr : bgr.clone();
  const uchar* __restrict a = img.ptr<uchar>();
  const int n = rows * cols, stride = 3 * cols, total = 3 * n;
  std::vector<float> buffer(static_cast<size_t>(8) * n);
  float* __restrict dx = buffer.data();
  float* __restrict dy = dx + total;
  float* __restrict mag = dy + total;
  float* __restrict bin = mag + n;
  for (int i = 3; i + 3 < total; ++i) dx[i] = static_cast<float>(a[i + 3]) - a[i - 3];
  for (int y = 0; y < rows; ++y) {
    const int row = y * stride, last = row + stride - 3;
    for (int c = 0; c < 3; ++c) {
      dx[row + c] = static_cast<float>(a[std::min(row + 3, last) + c]) - a[row + c];
      dx[last + c] = static_cast<float>(a[last + c]) - a[std::max(last - 3, row) + c];
    }
  }
  for (int i = stride; i + stride < total; ++i)
    dy[i] = static_cast<float>(a[i + stride]) - a[i - stride];
  const int last_row = total - stride;
  for (int i = 0; i < stride; ++i) {
    dy[i] = static_cast<float>(a[std::min(i + stride, last_row + i)]) - a[i];
    dy[last_row + i] = static_cast<float>(a[last_row + i]) - a[std::max(last_row + i - stride, i)];
  }
  for (int j = 0; j < n; ++j) {
    const float* ddx = dx + 3 * j;
    const float* ddy = dy + 3 * j;
    float e = ddx[0] * ddx[0] + ddy[0] * ddy[0], gx = ddx[0], gy = ddy[0];
    for (int c = 1; c < 3; ++c) {
      const float ec = ddx[c] * ddx[c] + ddy[c] * ddy[c];
      gx = ec > e ? ddx[c] : gx;
      gy = ec > e ? ddy[c] : gy;
      e = ec > e ? ec : e;
    }
    mag[j] = std::sqrt(e);
    const float o = FastAtan2(gy, gx) * kBinsPerRadian;
    bin[j] = o < 0 ? o + kBins : o;
  }
  std::vector<int> cell_offset(cols);  // no division per pixel: cell is a run-time value
  for (int x = 0; x < cols; ++x) cell_offset[x] = (x / cell) * kBins;
  for (int y = 0; y < rows; ++y) {
    float* hrow = hist.data() + static_cast<size_t>(y / cell) * wc * kBins;
    const float* m = mag + y * cols;
    const float* o = bin + y * cols;
    for (int x = 0; x < cols; ++x) {
      if (m[x] <= 0) continue;
      const int whole = static_cast<int>(o[x]);  // o is in [0, 18]: 18 is bin 0
      const float w1 = o[x] - static_cast<float>(whole);
      const int b0 = whole >= kBins ? whole - kBins : whole, b1 = b0 + 1 == kBins ? 0 : b0 + 1;
      float* h = hrow + cell_offset[x];
      h[b0] += m[x] * (1 - w1);
      h[b1] += m[x] * w1;
    }
  }
  // Energy of each cell's unsigned histogram, with a border of replicated cells so every cell
  // has its four 2x2 blocks.
  const int ew = wc + 2;
  std::vector<float> energy(static_cast<size_t>(hc + 2) * ew);
  for (int cy = -1; cy <= hc; ++cy)
    for (int cx = -1; cx <= wc; ++cx) {
      const float* h =
          hist.data() +
          (static_cast<size_t>(std::clamp(cy, 0, hc - 1)) * wc + std::clamp(cx, 0, wc - 1)) * kBins;
      float e = 0;
      for (int o = 0; o < 9; ++o) e += (h[o] + h[o + 9]) * (h[o] + h[o + 9]);
      energy[static_cast<size_t>(cy + 1) * ew + cx + 1] = e;
    }
  auto E = [&](int cy, int cx) { return energy[static_cast<size_t>(cy + 1) * ew + cx + 1]; };
  std::vector<cv::Mat> out(kFhogChannels);
  for (auto& m : out) m.create(hc, wc, CV_32F);
  constexpr float kEps = 1e-4f, kTrunc = 0.2f;
  float* dst[kFhogChannels];
  for (int cy = 0; cy < hc; ++cy) {
    for (int c = 0; c < kFhogChannels; ++c) dst[c] = out[c].ptr<float>(cy);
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
        dst[o][cx] = 0.5f * s;
      }
      for (int o = 0; o < 9; ++o) {
        float s = 0;
        for (int i = 0; i < 4; ++i) s += std::min((h[o] + h[o + 9]) * n[i], kTrunc);
        dst[kBins + o][cx] = 0.5f * s;
      }
      for (int i = 0; i < 4; ++i) dst[27 + i][cx] = 0.2357f * texture[i];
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
