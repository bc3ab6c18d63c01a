#include "apps/tracker_eval.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <memory>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/tracking.hpp>
#include <opencv2/tracking/tracking_legacy.hpp>
#include <opencv2/videoio.hpp>
#include <sstream>

#include "apps/front_end.h"
#include "apps/plot.h"
#include "io/input_error.h"
#include "io/json_writer.h"
#include "io/run.h"
#include "sim/random.h"
#include "vision/kcf_tracker.h"

namespace camsonar {
namespace {

// How much of the person a frame shows. A person hidden by something in front is occluded; one
// mostly beyond the image's edge (or not projectable) is out of view, which is not an occlusion.
enum class View { kClear, kPartly, kOccluded, kOutOfView };

struct Frame {
  double t = 0;
  PixelBox truth;  // NaN when not projectable
  double visible = 1;
  View view = View::kClear;
};

// Area shared by two boxes, px^2.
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

// Clear: more than 90% of the person visible; occluded: less than 5% visible while at least half
// of the truth box lies inside the image; out of view: less than 5% visible otherwise.
View Classify(const PixelBox& b, double visible, int width, int height) {
  if (!std::isfinite(b.u) || !(b.w > 0 && b.h > 0)) return View::kOutOfView;
  if (visible > 0.9) return View::kClear;
  if (visible >= 0.05) return View::kPartly;
  const PixelBox image{width / 2.0, height / 2.0, static_cast<double>(width),
                       static_cast<double>(height)};
  const double inside = Overlap(b, image) / (b.w * b.h);
  return inside >= 0.5 ? View::kOccluded : View::kOutOfView;
}

// A sequence: frames read one at a time, with the truth box of each.
class Sequence {
 public:
  explicit Sequence(const std::string& dir) {
    if (std::filesystem::exists(dir + "/groundtruth_rect.txt")) {
      LoadOtb(dir);
    } else {
      run_ = std::make_unique<camsonar::Run>(LoadRun(dir));
      if (!run_->has_truth) throw InputError(dir, 0, "eval-tracker needs truth.csv");
      if (run_->config.frame_source == FrameSource::kNone)
        throw InputError(dir, 0, "the run has no frames");
      size_t j = 0;
      for (const FrameStamp& f : run_->frames) {
        while (j < run_->truth.size() && run_->truth[j].t < f.t - 1e-9) ++j;
        Frame fr;
        fr.t = f.t;
        if (j < run_->truth.size() && std::abs(run_->truth[j].t - f.t) < 1e-6) {
          fr.truth = run_->truth[j].box;
          fr.visible = run_->truth[j].visible;
        } else {
          fr.truth = {std::nan(""), std::nan(""), std::nan(""), std::nan("")};
          fr.visible = 0;
        }
        frames_.push_back(fr);
      }
      camera_ = run_->config.camera;
      if (run_->config.frame_source == FrameSource::kVideo) {
        cap_.open(dir + "/" + run_->config.video_file, cv::CAP_ANY);
        if (!cap_.isOpened())
          throw InputError(dir + "/" + run_->config.video_file, 0, "cannot open video");
      }
    }
    for (Frame& f : frames_) f.view = Classify(f.truth, f.visible, camera_.width, camera_.height);
  }
  const std::vector<Frame>& frames() const { return frames_; }
  const camsonar::Run* run() const { return run_.get(); }
  bool ours() const { return run_ != nullptr; }
  const CameraModel& camera() const { return camera_; }
  cv::Mat Read(size_t i) {
    cv::Mat f;
    if (!otb_images_.empty()) {
      f = cv::imread(otb_images_[i], cv::IMREAD_COLOR);
    } else if (cap_.isOpened()) {
      cap_.read(f);
    } else {
      f = cv::imread(FrameImagePath(*run_, static_cast<long>(i)), cv::IMREAD_COLOR);
    }
    if (f.empty()) {
      throw InputError(otb_images_.empty() ? "frame " + std::to_string(i) : otb_images_[i], 0,
                       "cannot be read as an image");
    }
    if (f.cols != camera_.width || f.rows != camera_.height) {
      throw InputError(otb_images_.empty() ? "frame " + std::to_string(i) : otb_images_[i], 0,
                       "is " + std::to_string(f.cols) + "x" + std::to_string(f.rows) +
                           ", the sequence's frames " + std::to_string(camera_.width) + "x" +
                           std::to_string(camera_.height));
    }
    return f;
  }

 private:
  // OTB: one box per line, "x,y,w,h" (top-left corner and size, pixels) separated by commas,
  // tabs or spaces; a line of four NaN marks a frame without the target (as some benchmarks
  // write it). Frame k's image is img/%04d.jpg (k from 1); every one must exist and be
  // readable. Frames are taken 1/30 s apart (OTB gives no times).
  void LoadOtb(const std::string& dir) {
    const std::string gt = dir + "/groundtruth_rect.txt";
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
          throw InputError(gt, n, "'" + tok + "' is not a number");
        v.push_back(x);
      }
      if (v.size() != 4)
        throw InputError(gt, n, "expected 4 values x,y,w,h, found " + std::to_string(v.size()));
      Frame f;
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
        f.truth = {v[0] + v[2] / 2, v[1] + v[3] / 2, v[2], v[3]};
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
  std::unique_ptr<camsonar::Run> run_;
  std::vector<Frame> frames_;
  std::vector<std::string> otb_images_;
  cv::VideoCapture cap_;
  CameraModel camera_;
};

// Hidden behind something while in view (out of view is not an occlusion).
bool Hidden(const Frame& f) { return f.view == View::kOccluded; }
bool Shown(const Frame& f) { return f.view == View::kClear || f.view == View::kPartly; }

// An absence of the person, as someone watching would count it: a stretch of frames of one kind
// (occluded: a full occlusion; out of view: the person walked out of the image), ended by the
// person showing again, and joined with the next such stretch when the person shows between
// them for less than the 0.5 s a tracker is given to re-acquire and never becomes half visible
// (a glimpse, not an emergence).
struct Absence {
  double start_t = 0;
  size_t end = 0;  // the first frame after it with the person (partly) visible again
  double duration = 0;
  int glimpses = 0;
};

std::vector<Absence> Absences(const std::vector<Frame>& frames, size_t begin, size_t end,
                              View kind) {
  std::vector<Absence> out;
  auto gone = [&](size_t k) { return frames[k].view == kind; };
  size_t i = begin;
  while (i < end) {
    if (!gone(i)) {
      ++i;
      continue;
    }
    Absence a;
    a.start_t = frames[i].t;
    for (;;) {
      while (i < end && gone(i)) ++i;
      if (i >= end || !Shown(frames[i])) break;  // ran out, or turned into the other absence
      a.end = i;
      size_t j = i;  // is what follows a glimpse?
      while (j < end && Shown(frames[j]) && frames[j].visible < 0.5 &&
             frames[j].t - frames[i].t < 0.5)
        ++j;
      if (j < end && gone(j)) {
        ++a.glimpses;
        i = j;
        continue;
      }
      out.push_back(a);
      out.back().duration = frames[a.end].t - a.start_t;
      break;
    }
  }
  return out;
}

struct ReacquireCounts {
  int ended = 0, fast = 0;
  void Add(double when) {
    ++ended;
    fast += std::isfinite(when) && when <= 0.5;
  }
};

struct Result {
  std::string name;
  std::vector<PixelBox> boxes;
  std::vector<bool> lost;
  std::vector<double> pce, peak;  // ours only
  double seconds = 0;
  long updates = 0;
};

}  // namespace

std::string EvalTracker(const TrackerEvalOptions& o) {
  Sequence seq(o.sequence);
  const TrackerOptions to =
      o.tracker_options.empty() ? TrackerOptions() : TrackerOptions::Load(o.tracker_options);
  const std::vector<Frame>& frames = seq.frames();
  size_t n = frames.size();
  if (o.max_frames > 0) n = std::min(n, static_cast<size_t>(o.max_frames));
  // Start at the first frame where the person is clearly visible.
  size_t first = 0;
  while (first < n && frames[first].view != View::kClear) ++first;
  if (first >= n) throw InputError(o.sequence, 0, "the person is never clearly visible");
  const PixelBox init = frames[first].truth;
  const cv::Rect init_rect(static_cast<int>(init.u - init.w / 2),
                           static_cast<int>(init.v - init.h / 2), static_cast<int>(init.w),
                           static_cast<int>(init.h));

  if (o.prior != "truth" && o.prior != "estimator" && o.prior != "none")
    throw std::invalid_argument("--prior must be truth, estimator or none");
  // With the estimator's prior our tracker runs as `camsonar track` runs it (the GPR sonar
  // localiser and the paper's EKF steering it, initialised at frame 0 from the run's start
  // position); it is scored from the same first clear frame as the others.
  const bool estimator_prior = o.prior == "estimator";
  std::vector<FrontEndStats::Frame> front_end;
  FrontEndStats fe_stats;
  if (estimator_prior) {
    if (!seq.run()) throw std::invalid_argument("--prior=estimator needs one of our runs");
    if (seq.run()->sonar.empty())
      throw InputError(o.sequence, 0, "--prior=estimator needs the run's sonar readings");
    std::fprintf(stderr, "  eval-tracker: the front ends as track runs them\n");
    RunFrontEnds(*seq.run(), o.sonar_model, to, true, true, &fe_stats);
    front_end = fe_stats.per_frame;
  }
  const bool truth_prior = o.prior == "truth" && seq.ours() && o.prior_sigma_px > 0;
  KcfTracker ours(to, seq.camera());
  cv::Ptr<cv::Tracker> kcf = cv::TrackerKCF::create(), csrt = cv::TrackerCSRT::create();
  cv::Ptr<cv::legacy::Tracker> mosse = cv::legacy::TrackerMOSSE::create();
  std::vector<Result> results(o.peers ? 4 : 1);
  results[0].name = "camsonar";
  if (o.peers) {
    results[1].name = "opencv_kcf";
    results[2].name = "opencv_csrt";
    results[3].name = "opencv_mosse";
  }
  Rng rng(7, 70);
  using Clock = std::chrono::steady_clock;
  // With the estimator's prior our tracker has already run; frames are read for the peers only.
  const bool read_frames = !estimator_prior || o.peers;
  for (size_t i = 0; i < n; ++i) {
    const cv::Mat frame = read_frames ? seq.Read(i) : cv::Mat();
    if (i < first) continue;
    TrackerOutput out;
    if (estimator_prior) {
      out = front_end[i].out;
    } else if (i == first) {
      ours.Init(frame, init);
      out.box = init;
      out.pce = out.peak = 1.0;
      out.lost = false;
    } else {
      // The prior: what an estimator would predict, here the truth blurred by its uncertainty.
      TrackerPrior prior;
      const PixelBox& tb = frames[i].truth;
      if (truth_prior && std::isfinite(tb.u)) {
        prior.valid = true;
        prior.uv = Eigen::Vector2d(tb.u + rng.Normal(0, o.prior_sigma_px),
                                   tb.v + rng.Normal(0, o.prior_sigma_px));
        prior.covariance = o.prior_sigma_px * o.prior_sigma_px * Eigen::Matrix2d::Identity();
        prior.scale = tb.h / init.h;
        prior.scale_sigma = 0.05 * prior.scale;
      }
      const auto t0 = Clock::now();
      out = ours.Update(frame, prior.valid ? &prior : nullptr);
      results[0].seconds += std::chrono::duration<double>(Clock::now() - t0).count();
    }
    results[0].boxes.push_back(out.box);
    results[0].lost.push_back(out.lost);
    results[0].pce.push_back(out.pce);
    results[0].peak.push_back(out.peak);
    if (o.peers && i == first) {
      kcf->init(frame, init_rect);
      csrt->init(frame, init_rect);
      mosse->init(frame, cv::Rect2d(init_rect));
      for (size_t k = 1; k < results.size(); ++k) {
        results[k].boxes.push_back(init);
        results[k].lost.push_back(false);
      }
    } else if (o.peers) {
      int k = 1;
      for (cv::Tracker* t : {kcf.get(), csrt.get()}) {
        cv::Rect r;
        const auto t0 = Clock::now();
        const bool ok = t->update(frame, r);
        results[k].seconds += std::chrono::duration<double>(Clock::now() - t0).count();
        results[k].boxes.push_back({r.x + r.width / 2.0, r.y + r.height / 2.0,
                                    static_cast<double>(r.width), static_cast<double>(r.height)});
        results[k].lost.push_back(!ok);
        ++k;
      }
      cv::Rect2d r2;
      const auto t0 = Clock::now();
      const bool ok = mosse->update(frame, r2);
      results[3].seconds += std::chrono::duration<double>(Clock::now() - t0).count();
      results[3].boxes.push_back({r2.x + r2.width / 2, r2.y + r2.height / 2, r2.width, r2.height});
      results[3].lost.push_back(!ok);
    }
    if (i == first) continue;
    for (Result& r : results) ++r.updates;
    if ((i - first) % 250 == 0) std::fprintf(stderr, "  eval-tracker: frame %zu / %zu\n", i, n);
  }
  if (estimator_prior) {  // the front end's own timing, over every frame it tracked
    results[0].seconds = fe_stats.tracker_seconds;
    results[0].updates = static_cast<long>(front_end.size()) - 1;
  }

  OutputDir out(o.out_dir);
  const std::vector<Absence> occlusions =
      Absences(frames, first, first + results[0].boxes.size(), View::kOccluded);
  const std::vector<Absence> reentries =
      Absences(frames, first, first + results[0].boxes.size(), View::kOutOfView);
  std::vector<size_t> strict_ends;  // every frame where a hidden person shows again
  for (size_t i = first + 1; i < first + results[0].boxes.size(); ++i)
    if (Hidden(frames[i - 1]) && Shown(frames[i])) strict_ends.push_back(i);
  JsonWriter json;
  json.Begin()
      .String("sequence", o.sequence)
      .Number("frames", n - first)
      .String("prior", seq.ours() ? (truth_prior || estimator_prior ? o.prior : "none") : "none")
      .Number("prior_sigma_px", truth_prior ? o.prior_sigma_px : 0);
  json.String("options", to.ToString());
  std::string table;
  char buf[256];
  std::snprintf(buf, sizeof buf, "%-13s %9s %9s %8s %7s %10s %10s %9s %9s %9s\n", "tracker",
                "prec@20px", "succ_auc", "fps", "lost", "lost_rec", "false_lost", "reacq_s",
                "fast_all", "fast_2s");
  table += buf;
  for (const Result& r : results) {
    long eval = 0, within = 0, hidden = 0, hidden_flagged = 0, clear = 0, clear_flagged = 0,
         lost = 0, away = 0, away_flagged = 0;
    std::vector<double> ious;
    for (size_t k = 0; k < r.boxes.size(); ++k) {
      const Frame& f = frames[first + k];
      lost += r.lost[k];
      if (f.view == View::kOccluded) {
        ++hidden;
        hidden_flagged += r.lost[k];
        continue;
      }
      if (f.view == View::kOutOfView) {
        ++away;
        away_flagged += r.lost[k];
        continue;
      }
      if (f.view == View::kClear) {
        ++clear;
        clear_flagged += r.lost[k];
      }
      ++eval;
      const double d = std::hypot(r.boxes[k].u - f.truth.u, r.boxes[k].v - f.truth.v);
      within += d <= 20;
      ious.push_back(r.lost[k] ? 0.0 : IoU(r.boxes[k], f.truth));
    }
    double auc = 0;
    for (int th = 0; th <= 20; ++th) {
      long above = 0;
      for (double v : ious) above += v > th * 0.05;
      auc += ious.empty() ? 0 : static_cast<double>(above) / ious.size();
    }
    auc /= 21;
    // Re-acquisition: from the end of each full occlusion to IoU >= 0.5 again (not lost).
    auto reacquire_time = [&](size_t k) {
      for (size_t m = k; m < r.boxes.size() && frames[first + m].t - frames[first + k].t < 5.0;
           ++m) {
        if (!r.lost[m] && IoU(r.boxes[m], frames[first + m].truth) >= 0.5)
          return frames[first + m].t - frames[first + k].t;
      }
      return std::nan("");
    };
    ReacquireCounts all, short_ones, strict, reentry;
    std::vector<double> reacq;
    for (const Absence& a : reentries) reentry.Add(reacquire_time(a.end - first));
    for (const Absence& oc : occlusions) {
      const double when = reacquire_time(oc.end - first);
      reacq.push_back(when);
      all.Add(when);
      if (oc.duration <= 2.0) short_ones.Add(when);
    }
    for (size_t end : strict_ends) strict.Add(reacquire_time(end - first));
    if (&r == &results[0]) {
      std::ofstream f(out.File("camsonar_occlusions.csv"));
      f << "start_t,end_t,duration_s,glimpses,reacquire_s\n";
      for (size_t e = 0; e < occlusions.size(); ++e) {
        std::snprintf(buf, sizeof buf, "%.4f,%.4f,%.4f,%d,%.4f\n", occlusions[e].start_t,
                      frames[occlusions[e].end].t, occlusions[e].duration, occlusions[e].glimpses,
                      reacq[e]);
        f << buf;
      }
    }
    double reacq_mean = 0;
    int reacq_n = 0;
    for (double v : reacq) {
      if (std::isfinite(v)) {
        reacq_mean += v;
        ++reacq_n;
      }
    }
    reacq_mean = reacq_n ? reacq_mean / reacq_n : std::nan("");
    const double fps = r.seconds > 0 ? r.updates / r.seconds : 0;
    json.Begin(r.name)
        .Number("precision_20px", eval ? static_cast<double>(within) / eval : 0)
        .Number("success_auc", auc)
        .Number("fps", fps)
        .Number("lost_frames", lost)
        .Number("reacquire_s", reacq_mean)
        .Number("occlusions_ended", all.ended)
        .Number("reacquired_within_0_5s", all.fast)
        .Number("occlusions_up_to_2s", short_ones.ended)
        .Number("reacquired_within_0_5s_up_to_2s", short_ones.fast)
        .Number("strict_occlusions_ended", strict.ended)
        .Number("strict_reacquired_within_0_5s", strict.fast)
        .Number("reentries_into_view", reentry.ended)
        .Number("reacquired_within_0_5s_after_reentry", reentry.fast)
        .Number("lost_flag_recall",
                hidden ? static_cast<double>(hidden_flagged) / hidden : std::nan(""))
        .Number("lost_flag_on_clear",
                clear ? static_cast<double>(clear_flagged) / clear : std::nan(""))
        .Number("out_of_view_frames", away)
        .Number("lost_flag_out_of_view",
                away ? static_cast<double>(away_flagged) / away : std::nan(""))
        .End();
    std::snprintf(buf, sizeof buf,
                  "%-13s %9.3f %9.3f %8.1f %7ld %10.3f %10.3f %9.2f %6d/%-2d %6d/%-2d\n",
                  r.name.c_str(), eval ? static_cast<double>(within) / eval : 0, auc, fps, lost,
                  hidden ? static_cast<double>(hidden_flagged) / hidden : std::nan(""),
                  clear ? static_cast<double>(clear_flagged) / clear : std::nan(""), reacq_mean,
                  all.fast, all.ended, short_ones.fast, short_ones.ended);
    table += buf;
  }
  // PCE by how much of the person is visible (eq. PCE): does the threshold separate them?
  const Result& me = results[0];
  std::vector<double> by_class[4];  // indexed by View
  for (size_t k = 1; k < me.boxes.size(); ++k)
    by_class[static_cast<int>(frames[first + k].view)].push_back(me.pce[k]);
  const char* class_names[4] = {"clear", "partly_hidden", "fully_hidden", "out_of_view"};
  json.Begin("pce");
  std::string pce_table =
      "PCE of camsonar's response by visibility (median, 10th and 90th percentile, share below "
      "threshold):\n";
  for (int c = 0; c < 4; ++c) {
    std::vector<double> v = by_class[c];
    std::sort(v.begin(), v.end());
    auto q = [&](double f) {
      return v.empty() ? std::nan("") : v[static_cast<size_t>(f * (v.size() - 1))];
    };
    const double below =
        v.empty() ? std::nan("")
                  : static_cast<double>(std::lower_bound(v.begin(), v.end(), to.pce_threshold) -
                                        v.begin()) /
                        v.size();
    json.Begin(class_names[c])
        .Number("frames", v.size())
        .Number("median", q(0.5))
        .Number("p10", q(0.1))
        .Number("p90", q(0.9));
    json.Number("below_threshold", below).End();
    std::snprintf(buf, sizeof buf,
                  "  %-14s %5zu frames  median %.3f  p10 %.3f  p90 %.3f  below %.2f: %.3f\n",
                  class_names[c], v.size(), q(0.5), q(0.1), q(0.9), to.pce_threshold, below);
    pce_table += buf;
  }
  json.End();
  json.End();
  std::ofstream(out.File("metrics.json")) << json.str() << "\n";
  {
    std::ofstream f(out.File("camsonar_frames.csv"));
    f << "t,visible,view,pce,peak,lost,iou\n";
    for (size_t k = 0; k < me.boxes.size(); ++k) {
      const Frame& fr = frames[first + k];
      std::snprintf(buf, sizeof buf, "%.6f,%.4f,%s,%.5f,%.5f,%d,%.4f\n", fr.t,
                    std::isfinite(fr.truth.u) ? fr.visible : 0.0,
                    class_names[static_cast<int>(fr.view)], me.pce[k], me.peak[k],
                    static_cast<int>(me.lost[k]),
                    std::isfinite(fr.truth.u) ? IoU(me.boxes[k], fr.truth) : 0.0);
      f << buf;
    }
  }
  {  // the PCE distributions, as histograms over [0, 0.6]
    const cv::Scalar colours[3] = {{40, 160, 40}, {0, 140, 230}, {30, 30, 200}};
    std::vector<Series> hist;
    for (int c = 0; c < 3; ++c) {
      Series h{class_names[c], colours[c], {}, {}, {}};
      const int bins = 60;
      std::vector<double> count(bins, 0);
      for (double v : by_class[c]) count[std::min(bins - 1, static_cast<int>(v / 0.6 * bins))] += 1;
      for (int b = 0; b < bins; ++b) {
        h.t.push_back((b + 0.5) * 0.6 / bins);
        h.y.push_back(by_class[c].empty() ? 0 : count[b] / by_class[c].size());
      }
      hist.push_back(h);
    }
    Series th{"threshold " + std::to_string(to.pce_threshold).substr(0, 4),
              {0, 0, 0},
              {to.pce_threshold, to.pce_threshold},
              {0, 0.3},
              {}};
    hist.push_back(th);
    WritePanels(
        {PlotPanel(
            "PCE of the response map by visibility of the person (fraction of frames per bin)",
            "share", hist, 1000, 360, "%.2f")},
        out.File("pce_histogram.png"));
  }
  out.Commit();
  return table + pce_table;
}

std::string TrackVideo(const std::string& video, const cv::Rect2d& init,
                       const std::string& tracker_options, const std::string& out_dir) {
  cv::VideoCapture cap(video, cv::CAP_ANY);
  if (!cap.isOpened()) throw InputError(video, 0, "cannot be opened as a video");
  cv::Mat frame;
  if (!cap.read(frame)) throw InputError(video, 0, "has no frames");
  if (!(init.width > 4 && init.height > 4 && init.x >= 0 && init.y >= 0 &&
        init.x + init.width <= frame.cols && init.y + init.height <= frame.rows)) {
    throw std::invalid_argument("--init box is not inside the " + std::to_string(frame.cols) + "x" +
                                std::to_string(frame.rows) + " frame");
  }
  const TrackerOptions to =
      tracker_options.empty() ? TrackerOptions() : TrackerOptions::Load(tracker_options);
  CameraModel cam;
  cam.width = frame.cols;
  cam.height = frame.rows;
  cam.fx = cam.fy = frame.cols;  // unknown intrinsics only scale Q_C
  KcfTracker tracker(to, cam);
  tracker.Init(frame, {init.x + init.width / 2, init.y + init.height / 2, init.width, init.height});
  OutputDir out(out_dir);
  const double fps_in = cap.get(cv::CAP_PROP_FPS) > 0 ? cap.get(cv::CAP_PROP_FPS) : 25.0;
  cv::VideoWriter writer(out.File("overlay.avi"), cv::CAP_OPENCV_MJPEG,
                         cv::VideoWriter::fourcc('M', 'J', 'P', 'G'), fps_in, frame.size());
  if (!writer.isOpened()) throw InputError(out.File("overlay.avi"), 0, "cannot create video");
  std::ofstream csv(out.File("frames.csv"));
  csv << "frame,u,v,w,h,pce,lost\n";
  long n = 0, lost = 0;
  double seconds = 0;
  TrackerOutput o;
  o.box = {init.x + init.width / 2, init.y + init.height / 2, init.width, init.height};
  o.pce = 1;
  o.lost = false;
  char buf[160];
  do {
    if (n > 0) {
      const auto t0 = std::chrono::steady_clock::now();
      o = tracker.Update(frame);
      seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      lost += o.lost;
    }
    const cv::Scalar colour = o.lost ? cv::Scalar(0, 0, 255) : cv::Scalar(0, 220, 0);
    cv::rectangle(frame, cv::Rect2d(o.box.u - o.box.w / 2, o.box.v - o.box.h / 2, o.box.w, o.box.h),
                  colour, 2);
    std::snprintf(buf, sizeof buf, "frame %ld  PCE %.3f  %s", n, o.pce,
                  o.lost ? "LOST" : "tracking");
    cv::putText(frame, buf, {8, 24}, cv::FONT_HERSHEY_SIMPLEX, 0.7, cv::Scalar(0, 0, 0), 3);
    cv::putText(frame, buf, {8, 24}, cv::FONT_HERSHEY_SIMPLEX, 0.7, colour, 1);
    writer.write(frame);
    std::snprintf(buf, sizeof buf, "%ld,%.3f,%.3f,%.3f,%.3f,%.5f,%d\n", n, o.box.u, o.box.v,
                  o.box.w, o.box.h, o.pce, static_cast<int>(o.lost));
    csv << buf;
    ++n;
    if (n % 500 == 0) std::fprintf(stderr, "  eval-tracker: frame %ld\n", n);
  } while (cap.read(frame));
  writer.release();
  csv.close();
  out.Commit();
  std::snprintf(buf, sizeof buf, "%ld frames, %ld lost, %.1f frames/s (updates only)\n", n, lost,
                seconds > 0 ? (n - 1) / seconds : 0.0);
  return buf;
}

}  // namespace camsonar
