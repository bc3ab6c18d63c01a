#include "eval/contact_sheet.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include "eval/truth.h"
#include "io/frame_reader.h"
#include "io/input_error.h"
#include "io/output_guard.h"

namespace camsonar {

void WriteContactSheet(const Run& run, int count, const std::string& png_path) {
  if (run.config.frame_source == FrameSource::kNone)
    throw InputError(run.dir, 0, "run has no frames");
  if (!run.has_truth) throw InputError(run.dir, 0, "a contact sheet needs truth.csv");
  const std::vector<const TruthSample*> truth = TruthAtTimes(run.truth, FrameTimes(run));
  // A third hidden, a third partly hidden, a third clear, each spread over the run.
  std::vector<long> hidden, partial, clear;
  for (size_t i = 0; i < truth.size(); ++i) {
    if (!truth[i] || !std::isfinite(truth[i]->box.u)) continue;
    const PixelBox& b = truth[i]->box;
    if (b.u < 0 || b.v < 0 || b.u >= run.config.camera.width || b.v >= run.config.camera.height)
      continue;
    const double v = truth[i]->visible;
    (v < 0.05 ? hidden : v < 0.7 ? partial : clear).push_back(static_cast<long>(i));
  }
  std::vector<long> pick;
  auto spread = [&](const std::vector<long>& from, int n) {
    for (int k = 0; k < n && !from.empty(); ++k)
      pick.push_back(from[(2 * k + 1) * from.size() / (2 * n)]);
  };
  const int third = count / 3;
  spread(hidden, third);
  spread(partial, third);
  spread(clear, count - static_cast<int>(pick.size()));
  std::sort(pick.begin(), pick.end());
  pick.erase(std::unique(pick.begin(), pick.end()), pick.end());

  const int tw = run.config.camera.width / 2, th = run.config.camera.height / 2, cols = 4;
  const int rows = static_cast<int>((pick.size() + cols - 1) / cols);
  cv::Mat sheet(std::max(1, rows) * th, cols * tw, CV_8UC3, cv::Scalar(30, 30, 30));
  FrameReader frames(run);
  for (size_t k = 0; k < pick.size(); ++k) {
    const long idx = pick[k];
    cv::Mat shown = frames.Read(static_cast<size_t>(idx));
    const TruthSample& s = *truth[idx];
    cv::rectangle(shown, cv::Rect2d(s.box.u - s.box.w / 2, s.box.v - s.box.h / 2, s.box.w, s.box.h),
                  cv::Scalar(0, 255, 0), 2);
    char label[96];
    std::snprintf(label, sizeof label, "t=%.2fs visible=%.2f", s.t, s.visible);
    cv::putText(shown, label, {8, 28}, cv::FONT_HERSHEY_SIMPLEX, 0.8, cv::Scalar(0, 0, 0), 4);
    cv::putText(shown, label, {8, 28}, cv::FONT_HERSHEY_SIMPLEX, 0.8, cv::Scalar(255, 255, 255), 2);
    cv::Mat small;
    cv::resize(shown, small, cv::Size(tw, th), 0, 0, cv::INTER_AREA);
    small.copyTo(
        sheet(cv::Rect(static_cast<int>(k % cols) * tw, static_cast<int>(k / cols) * th, tw, th)));
  }
  const std::string tmp = FreshPathBeside(png_path, ".png");
  if (!cv::imwrite(tmp, sheet)) throw InputError(png_path, 0, "cannot write image");
  std::filesystem::rename(tmp, png_path);
}

}  // namespace camsonar
