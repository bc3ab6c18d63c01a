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

#include "apps/plot.h"
#include "io/input_error.h"
#include "io/json_writer.h"
#include "io/run.h"
#include "sim/random.h"
#include "vision/kcf_tracker.h"

namespace camsonar {
namespace {

struct Frame {
  double t = 0;
  PixelBox truth;  // NaN when not projectable
  double visible = 1;
};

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
  }
  const std::vector<Frame>& frames() const { return frames_; }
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
    if (f.empty()) throw InputError("frame " + std::to_string(i), 0, "cannot be read");
    return f;
  }

 private:
  void LoadOtb(const std::string& dir) {
    std::ifstream in(dir + "/groundtruth_rect.txt");
    std::string line;
    int n = 0;
    while (std::getline(in, line)) {
      ++n;
      for (char& c : line)
        if (c == ',' || c == '\t') c = ' ';
      std::istringstream s(line);
      double x, y, w, h;
      if (!(s >> x >> y >> w >> h))
        throw InputError(dir + "/groundtruth_rect.txt", n, "expected x,y,w,h");
      Frame f;
      f.t = (n - 1) / 30.0;
      f.truth = {x + w / 2, y + h / 2, w, h};
      frames_.push_back(f);
      char name[64];
      std::snprintf(name, sizeof name, "/img/%04d.jpg", n);
      otb_images_.push_back(dir + name);
    }
    if (frames_.empty()) throw InputError(dir + "/groundtruth_rect.txt", 0, "no boxes");
    const cv::Mat first = cv::imread(otb_images_[0], cv::IMREAD_COLOR);
    if (first.empty()) throw InputError(otb_images_[0], 0, "cannot be read");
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

double IoU(const PixelBox& a, const PixelBox& b) {
  const double x0 = std::max(a.u - a.w / 2, b.u - b.w / 2),
               x1 = std::min(a.u + a.w / 2, b.u + b.w / 2);
  const double y0 = std::max(a.v - a.h / 2, b.v - b.h / 2),
               y1 = std::min(a.v + a.h / 2, b.v + b.h / 2);
  const double inter = std::max(0.0, x1 - x0) * std::max(0.0, y1 - y0);
  const double uni = a.w * a.h + b.w * b.h - inter;
  return uni > 0 ? inter / uni : 0;
}

struct Result {
  std::string name;
  std::vector<PixelBox> boxes;
  std::vector<bool> lost;
  std::vector<double> pce;  // ours only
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
  while (first < n && !(std::isfinite(frames[first].truth.u) && frames[first].visible > 0.9))
    ++first;
  if (first >= n) throw InputError(o.sequence, 0, "the person is never clearly visible");
  const PixelBox init = frames[first].truth;
  const cv::Rect init_rect(static_cast<int>(init.u - init.w / 2),
                           static_cast<int>(init.v - init.h / 2), static_cast<int>(init.w),
                           static_cast<int>(init.h));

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
  for (size_t i = 0; i < n; ++i) {
    const cv::Mat frame = seq.Read(i);
    if (i < first) continue;
    if (i == first) {
      ours.Init(frame, init);
      if (o.peers) {
        kcf->init(frame, init_rect);
        csrt->init(frame, init_rect);
        mosse->init(frame, cv::Rect2d(init_rect));
      }
      for (Result& r : results) {
        r.boxes.push_back(init);
        r.lost.push_back(false);
      }
      results[0].pce.push_back(1.0);
      continue;
    }
    // The prior: what an estimator would predict, here the truth blurred by its uncertainty.
    TrackerPrior prior;
    const PixelBox& tb = frames[i].truth;
    if (seq.ours() && o.prior_sigma_px > 0 && std::isfinite(tb.u)) {
      prior.valid = true;
      prior.uv = Eigen::Vector2d(tb.u + rng.Normal(0, o.prior_sigma_px),
                                 tb.v + rng.Normal(0, o.prior_sigma_px));
      prior.covariance = o.prior_sigma_px * o.prior_sigma_px * Eigen::Matrix2d::Identity();
      prior.scale = tb.h / init.h;
      prior.scale_sigma = 0.05 * prior.scale;
    }
    auto t0 = Clock::now();
    const TrackerOutput out = ours.Update(frame, prior.valid ? &prior : nullptr);
    results[0].seconds += std::chrono::duration<double>(Clock::now() - t0).count();
    results[0].boxes.push_back(out.box);
    results[0].lost.push_back(out.lost);
    results[0].pce.push_back(out.pce);
    if (o.peers) {
      int k = 1;
      for (cv::Tracker* t : {kcf.get(), csrt.get()}) {
        cv::Rect r;
        t0 = Clock::now();
        const bool ok = t->update(frame, r);
        results[k].seconds += std::chrono::duration<double>(Clock::now() - t0).count();
        results[k].boxes.push_back({r.x + r.width / 2.0, r.y + r.height / 2.0,
                                    static_cast<double>(r.width), static_cast<double>(r.height)});
        results[k].lost.push_back(!ok);
        ++k;
      }
      cv::Rect2d r2;
      t0 = Clock::now();
      const bool ok = mosse->update(frame, r2);
      results[3].seconds += std::chrono::duration<double>(Clock::now() - t0).count();
      results[3].boxes.push_back({r2.x + r2.width / 2, r2.y + r2.height / 2, r2.width, r2.height});
      results[3].lost.push_back(!ok);
    }
    for (Result& r : results) ++r.updates;
    if ((i - first) % 250 == 0) std::fprintf(stderr, "  eval-tracker: frame %zu / %zu\n", i, n);
  }

  JsonWriter json;
  json.Begin()
      .String("sequence", o.sequence)
      .Number("frames", n - first)
      .Number("prior_sigma_px", seq.ours() ? o.prior_sigma_px : 0);
  json.String("options", to.ToString());
  std::string table;
  char buf[256];
  std::snprintf(buf, sizeof buf, "%-13s %9s %9s %8s %7s %10s %10s %9s\n", "tracker", "prec@20px",
                "succ_auc", "fps", "lost", "lost_rec", "false_lost", "reacq_s");
  table += buf;
  for (const Result& r : results) {
    long eval = 0, within = 0, hidden = 0, hidden_flagged = 0, clear = 0, clear_flagged = 0,
         lost = 0;
    std::vector<double> ious;
    for (size_t k = 0; k < r.boxes.size(); ++k) {
      const Frame& f = frames[first + k];
      lost += r.lost[k];
      const bool in_view = std::isfinite(f.truth.u);
      const bool fully_hidden = !in_view || f.visible < 0.05;
      if (fully_hidden) {
        ++hidden;
        hidden_flagged += r.lost[k];
        continue;
      }
      if (f.visible > 0.9) {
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
    // Re-acquisition: from the end of each full occlusion to IoU >= 0.5 again.
    std::vector<double> reacq;
    for (size_t k = 1; k < r.boxes.size(); ++k) {
      const Frame& prev = frames[first + k - 1];
      const Frame& cur = frames[first + k];
      const bool was_hidden = std::isfinite(prev.truth.u) && prev.visible < 0.05;
      if (!(was_hidden && cur.visible >= 0.05)) continue;
      double when = std::nan("");
      for (size_t m = k; m < r.boxes.size() && frames[first + m].t - cur.t < 5.0; ++m) {
        if (!r.lost[m] && IoU(r.boxes[m], frames[first + m].truth) >= 0.5) {
          when = frames[first + m].t - cur.t;
          break;
        }
      }
      reacq.push_back(when);
    }
    double reacq_mean = 0;
    int reacq_n = 0, reacq_fast = 0;
    for (double v : reacq) {
      if (std::isfinite(v)) {
        reacq_mean += v;
        ++reacq_n;
        reacq_fast += v <= 0.5;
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
        .Number("occlusions_ended", reacq.size())
        .Number("reacquired_within_0_5s", reacq_fast)
        .Number("lost_flag_recall",
                hidden ? static_cast<double>(hidden_flagged) / hidden : std::nan(""))
        .Number("lost_flag_on_clear",
                clear ? static_cast<double>(clear_flagged) / clear : std::nan(""))
        .End();
    std::snprintf(buf, sizeof buf, "%-13s %9.3f %9.3f %8.1f %7ld %10.3f %10.3f %9.2f\n",
                  r.name.c_str(), eval ? static_cast<double>(within) / eval : 0, auc, fps, lost,
                  hidden ? static_cast<double>(hidden_flagged) / hidden : std::nan(""),
                  clear ? static_cast<double>(clear_flagged) / clear : std::nan(""), reacq_mean);
    table += buf;
  }
  // PCE by how much of the person is visible (eq. PCE): does the threshold separate them?
  const Result& me = results[0];
  std::vector<double>
      by_class[3];  // clear (> 0.9), partly hidden (0.05-0.9), fully hidden (< 0.05)
  for (size_t k = 1; k < me.boxes.size(); ++k) {
    const Frame& f = frames[first + k];
    const int c = (!std::isfinite(f.truth.u) || f.visible < 0.05) ? 2 : f.visible > 0.9 ? 0 : 1;
    by_class[c].push_back(me.pce[k]);
  }
  const char* class_names[3] = {"clear", "partly_hidden", "fully_hidden"};
  json.Begin("pce");
  std::string pce_table =
      "PCE of camsonar's response by visibility (median, 10th and 90th percentile, share below "
      "threshold):\n";
  for (int c = 0; c < 3; ++c) {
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
  OutputDir out(o.out_dir);
  std::ofstream(out.File("metrics.json")) << json.str() << "\n";
  {
    std::ofstream f(out.File("camsonar_frames.csv"));
    f << "t,visible,pce,lost,iou\n";
    for (size_t k = 0; k < me.boxes.size(); ++k) {
      const Frame& fr = frames[first + k];
      std::snprintf(buf, sizeof buf, "%.6f,%.4f,%.5f,%d,%.4f\n", fr.t,
                    std::isfinite(fr.truth.u) ? fr.visible : 0.0, me.pce[k],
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
