#include "eval/sequence.h"

#include <cmath>
#include <filesystem>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <sstream>
#include <stdexcept>

#include "eval/truth.h"
#include "io/input_error.h"
#include "io/input_file.h"

namespace camsonar {

const char* ViewName(View v) {
  static const char* names[4] = {"clear", "partly_hidden", "fully_hidden", "out_of_view"};
  return names[static_cast<int>(v)];
}

double Overlap(const PixelBox& a, const PixelBox& b) {
  const double x0 = std::max(a.u - a.w / 2, b.u - b.w / 2),
               x1 = std::min(a.u + a.w / 2, b.u + b.w / 2);
  const double y0 = std::max(a.v - a.h / 2, b.v - b.h / 2),
               y1 = std::min(a.v + a.h / 2, b.v + b.h / 2);
  return std::max(0.0, x1 - x0) * std::max(0.0, y1 - y0);
}

double IoU(const PixelBox& a, const PixelBox& b) {
  const double inter = Overlap(a, b);
  const double uni = a.w * a.h + b.w * b.h - inter;
  return uni > 0 ? inter / uni : 0;
}

View Classify(const PixelBox& b, double visible, int width, int height) {
  if (!std::isfinite(b.u) || !(b.w > 0 && b.h > 0)) return View::kOutOfView;
  if (visible > 0.9) return View::kClear;
  if (visible >= 0.05) return View::kPartly;
  const PixelBox image{width / 2.0, height / 2.0, static_cast<double>(width),
                       static_cast<double>(height)};
  const double inside = Overlap(b, image) / (b.w * b.h);
  return inside >= 0.5 ? View::kOccluded : View::kOutOfView;
}

Sequence::Sequence(const std::string& video, const std::vector<MotBox>& track,
                   const std::map<long, std::vector<MotBox>>* everyone)
    : name_("id " + std::to_string(track.empty() ? 0 : track.front().id)) {
  if (track.empty()) throw std::invalid_argument("an empty MOT track");
  video_.open(video, cv::CAP_ANY);
  if (!video_.isOpened()) throw InputError(video, 0, "cannot be opened as a video");
  camera_.width = static_cast<int>(video_.get(cv::CAP_PROP_FRAME_WIDTH));
  camera_.height = static_cast<int>(video_.get(cv::CAP_PROP_FRAME_HEIGHT));
  if (camera_.width <= 0 || camera_.height <= 0) throw InputError(video, 0, "has no frame size");
  camera_.fx = camera_.fy = camera_.width;  // unknown: only scales Q_C
  const double fps = video_.get(cv::CAP_PROP_FPS) > 0 ? video_.get(cv::CAP_PROP_FPS) : 25.0;
  const long n_video = static_cast<long>(video_.get(cv::CAP_PROP_FRAME_COUNT));
  video_offset_ = track.front().frame - 1;
  const long last = track.back().frame - 1;
  if (n_video > 0 && last >= n_video)
    throw InputError(video, 0,
                     "has " + std::to_string(n_video) +
                         " frames; the ground truth "
                         "has a box in frame " +
                         std::to_string(last + 1));
  size_t k = 0;
  for (long f = video_offset_; f <= last; ++f) {
    SequenceFrame fr;
    fr.t = f / fps;
    fr.truth = {std::nan(""), std::nan(""), std::nan(""), std::nan("")};
    fr.visible = 0;
    fr.view = View::kOutOfView;
    if (k < track.size() && track[k].frame - 1 == f) {
      const MotBox& b = track[k++];
      fr.truth = b.box;
      const bool inside =
          b.box.u >= 0 && b.box.v >= 0 && b.box.u < camera_.width && b.box.v < camera_.height;
      fr.visible = b.consider ? 1.0 : 0.0;
      fr.view = !inside ? View::kOutOfView : b.consider ? View::kClear : View::kOccluded;
    }
    frames_.push_back(fr);
  }
  if (everyone) {
    for (const auto& [id, other] : *everyone) {
      if (id == track.front().id) continue;
      for (const MotBox& b : other) {
        const long i = b.frame - 1 - video_offset_;
        if (i >= 0 && i < static_cast<long>(frames_.size())) frames_[i].others.push_back(b.box);
      }
    }
  }
}

Sequence::Sequence(const std::string& dir) : name_(dir) {
  if (std::filesystem::exists(dir + "/groundtruth_rect.txt")) {
    LoadOtb(dir);
  } else {
    run_ = std::make_unique<Run>(LoadRun(dir));
    if (!run_->has_truth) throw InputError(dir, 0, "eval-tracker needs truth.csv");
    reader_ = std::make_unique<FrameReader>(*run_);
    const std::vector<const TruthSample*> truth = TruthAtTimes(run_->truth, FrameTimes(*run_));
    for (size_t i = 0; i < run_->frames.size(); ++i) {
      SequenceFrame fr;
      fr.t = run_->frames[i].t;
      if (truth[i]) {
        fr.truth = truth[i]->box;
        fr.visible = truth[i]->visible;
      } else {
        fr.truth = {std::nan(""), std::nan(""), std::nan(""), std::nan("")};
        fr.visible = 0;
      }
      frames_.push_back(fr);
    }
    camera_ = run_->config.camera;
  }
  for (SequenceFrame& f : frames_)
    f.view = Classify(f.truth, f.visible, camera_.width, camera_.height);
}

cv::Mat Sequence::Read(size_t i) {
  if (reader_) return reader_->Read(i);
  if (video_.isOpened()) {
    const long want = video_offset_ + static_cast<long>(i);
    if (want < video_next_) throw std::logic_error("video frames are read forward only");
    cv::Mat f;
    while (video_next_ <= want && video_.read(f)) ++video_next_;
    if (video_next_ <= want || f.empty())
      throw InputError(name_, 0, "video ends before frame " + std::to_string(want + 1));
    return f;
  }
  const cv::Mat f = cv::imread(otb_images_[i], cv::IMREAD_COLOR);
  if (f.empty()) throw InputError(otb_images_[i], 0, "cannot be read as an image");
  if (f.cols != camera_.width || f.rows != camera_.height) {
    throw InputError(otb_images_[i], 0,
                     "is " + std::to_string(f.cols) + "x" + std::to_string(f.rows) +
                         ", the sequence's frames " + std::to_string(camera_.width) + "x" +
                         std::to_string(camera_.height));
  }
  return f;
}

// OTB: one box per line, "x,y,w,h" (top-left corner and size, pixels) separated by commas,
// tabs or spaces; a line of four NaN marks a frame without the target (as some benchmarks
// write it). Frame k's image is img/%04d.jpg (k from 1); every one must exist and be
// readable. Frames are taken 1/30 s apart (OTB gives no times).
void Sequence::LoadOtb(const std::string& dir) {
  const std::string gt = dir + "/groundtruth_rect.txt";
  RequireRegularFile(gt, "OTB ground truth");
  std::ifstream in(gt);
  if (!in) throw InputError(gt, 0, "cannot be opened");
  std::string line;
  int n = 0;
  while (std::getline(in, line)) {
    ++n;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.find_first_not_of(" \t") == std::string::npos) {
      // Trailing blank lines are common; a blank line inside is not.
      std::string rest;
      while (std::getline(in, rest))
        if (rest.find_first_not_of(" \t\r") != std::string::npos)
          throw InputError(gt, n, "blank line before more boxes");
      break;
    }
    for (char& c : line)
      if (c == ',' || c == '\t') c = ' ';
    std::istringstream s(line);
    std::vector<double> v;
    std::string tok;
    while (s >> tok) {
      char* end = nullptr;
      const double x = std::strtod(tok.c_str(), &end);
      if (end == tok.c_str() || *end != '\0')
        throw InputError(gt, n, Excerpt(tok) + " is not a number");
      v.push_back(x);
    }
    if (v.size() != 4)
      throw InputError(gt, n, "expected 4 values x,y,w,h, found " + std::to_string(v.size()));
    SequenceFrame f;
    f.t = (n - 1) / 30.0;
    const int nans = std::isnan(v[0]) + std::isnan(v[1]) + std::isnan(v[2]) + std::isnan(v[3]);
    if (nans == 4) {
      f.truth = {std::nan(""), std::nan(""), std::nan(""), std::nan("")};
      f.visible = 0;
    } else if (nans > 0 || !std::isfinite(v[0] + v[1] + v[2] + v[3])) {
      throw InputError(gt, n, "a box is four numbers, or four NaN for a frame without it");
    } else if (!(v[2] > 0 && v[3] > 0)) {
      throw InputError(gt, n, "width and height must be positive");
    } else {
      // OTB's x, y are 1-based: the image's first pixel is at 1.
      f.truth = {v[0] - 1 + v[2] / 2, v[1] - 1 + v[3] / 2, v[2], v[3]};
    }
    frames_.push_back(f);
    char name[64];
    std::snprintf(name, sizeof name, "/img/%04d.jpg", n);
    otb_images_.push_back(dir + name);
    if (!std::filesystem::exists(otb_images_.back()))
      throw InputError(
          otb_images_.back(), 0,
          "missing: groundtruth_rect.txt has a box for it (line " + std::to_string(n) + ")");
  }
  if (frames_.empty()) throw InputError(gt, 0, "no boxes");
  const cv::Mat first = cv::imread(otb_images_[0], cv::IMREAD_COLOR);
  if (first.empty()) throw InputError(otb_images_[0], 0, "cannot be read as an image");
  camera_.width = first.cols;
  camera_.height = first.rows;
  camera_.fx = camera_.fy = first.cols;  // unknown: only scales Q_C
}

}  // namespace camsonar
