#include "apps/tracker_eval.h"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <memory>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include "eval/mot.h"
#include "eval/peer_trackers.h"
#include "eval/tracker_report.h"
#include "io/input_error.h"
#include "io/mjpeg_avi_writer.h"
#include "io/run.h"
#include "sim/random.h"

namespace camsonar {
namespace {

using Clock = std::chrono::steady_clock;
double Since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

// With the estimator's prior our tracker runs as `camsonar track` runs it (the GPR sonar
// localiser and the paper's EKF steering it, initialised at frame 0 from the run's start
// position); it is scored from the same first clear frame as the others.
TrackerTrace OursWithEstimatorPrior(const Sequence& seq, const TrackerEvalOptions& o, size_t first,
                                    size_t n) {
  if (!seq.run()) throw std::invalid_argument("--prior=estimator needs one of our runs");
  const Run& run = *seq.run();
  if (run.sonar.empty())
    throw InputError(o.sequence, 0, "--prior=estimator needs the run's sonar readings");
  std::fprintf(stderr, "  eval-tracker: the front ends as track runs them\n");
  FrontEndOptions fo = o.pipeline.front_end;
  fo.camera = fo.sonar = true;
  const SensorSuite sensors = SensorSuite::FromModels(run.config.camera, run.config.sonar);
  FrontEndStats stats;
  RunSteeredFrontEnds(run, o.sonar_model, o.pipeline, fo, sensors, &stats);
  TrackerTrace ours{"camsonar", {}, {}, {}, {}, 0, 0};
  for (size_t i = first; i < n; ++i) {
    const TrackerOutput& out = stats.per_frame[i].out;
    ours.Add(out.box, out.lost, out.pce, out.peak);
  }
  ours.seconds = stats.tracker_seconds;  // the front end's own timing, over every frame
  ours.updates = static_cast<long>(stats.per_frame.size()) - 1;
  return ours;
}

// Whether our tracker is given the blurred truth as its prior (our runs only).
bool UsesTruthPrior(const Sequence& seq, const TrackerEvalOptions& o) {
  return o.prior == EvalPrior::kTruth && seq.ours() && o.prior_sigma_px > 0;
}

// The prior an estimator would give, here the truth blurred by its uncertainty.
TrackerPrior TruthPrior(const PixelBox& tb, const PixelBox& init, double sigma_px, Rng* rng) {
  TrackerPrior prior;
  if (!std::isfinite(tb.u)) return prior;
  prior.valid = true;
  prior.uv = Eigen::Vector2d(tb.u + rng->Normal(0, sigma_px), tb.v + rng->Normal(0, sigma_px));
  prior.covariance = sigma_px * sigma_px * Eigen::Matrix2d::Identity();
  prior.scale = tb.h / init.h;
  prior.scale_sigma = 0.05 * prior.scale;
  return prior;
}

// Every tracker over frames [first, n): ours (unless already run with the estimator's prior)
// and the peers, on the same decoded frames.
std::vector<TrackerTrace> RunTrackers(Sequence& seq, const TrackerEvalOptions& o, size_t first,
                                      size_t n) {
  const std::vector<SequenceFrame>& frames = seq.frames();
  const TrackerOptions& to = o.pipeline.front_end.tracker;
  // Every tracker starts from the same whole-pixel box: the truth's, rounded.
  const PixelBox& tb = frames[first].truth;
  const cv::Rect init_rect(static_cast<int>(std::lround(tb.u - tb.w / 2)),
                           static_cast<int>(std::lround(tb.v - tb.h / 2)),
                           static_cast<int>(std::max(1L, std::lround(tb.w))),
                           static_cast<int>(std::max(1L, std::lround(tb.h))));
  const PixelBox init{init_rect.x + init_rect.width / 2.0, init_rect.y + init_rect.height / 2.0,
                      static_cast<double>(init_rect.width), static_cast<double>(init_rect.height)};
  const bool estimator_prior = o.prior == EvalPrior::kEstimator;
  const bool truth_prior = UsesTruthPrior(seq, o);
  std::vector<TrackerTrace> traces(1);
  if (estimator_prior) traces[0] = OursWithEstimatorPrior(seq, o, first, n);
  traces[0].name = "camsonar";
  std::vector<std::unique_ptr<PeerTracker>> peers;
  if (o.peers) peers = MakeOpenCvPeers();
  for (const auto& p : peers) traces.push_back({p->name(), {}, {}, {}, {}, 0, 0});
  KcfTracker ours(to, seq.camera());
  Rng rng(7, 70);
  if (estimator_prior && peers.empty()) return traces;  // no frame left to read
  for (size_t i = 0; i < n; ++i) {
    const cv::Mat frame = seq.Read(i);
    if (i < first) continue;
    if (i == first) {
      if (!estimator_prior) {
        ours.Init(frame, init);
        traces[0].Add(init, false, 1.0, 1.0);
      }
      for (size_t k = 0; k < peers.size(); ++k) {
        peers[k]->Init(frame, init_rect);
        traces[k + 1].Add(init, false);
      }
      continue;
    }
    if (!estimator_prior) {
      const TrackerPrior prior = TruthPrior(frames[i].truth, init, o.prior_sigma_px, &rng);
      const auto t0 = Clock::now();
      const TrackerOutput out = ours.Update(frame, truth_prior && prior.valid ? &prior : nullptr);
      traces[0].seconds += Since(t0);
      ++traces[0].updates;
      traces[0].Add(out.box, out.lost, out.pce, out.peak);
    }
    for (size_t k = 0; k < peers.size(); ++k) {
      PixelBox box;
      const auto t0 = Clock::now();
      const bool ok = peers[k]->Update(frame, &box);
      traces[k + 1].seconds += Since(t0);
      ++traces[k + 1].updates;
      traces[k + 1].AddUpdate(box, ok);
    }
    if ((i - first) % 250 == 0) std::fprintf(stderr, "  eval-tracker: frame %zu / %zu\n", i, n);
  }
  return traces;
}

}  // namespace

const EnumNames<EvalPrior>& EvalPriorNames() {
  static const EnumNames<EvalPrior> names = {{"truth", EvalPrior::kTruth},
                                             {"estimator", EvalPrior::kEstimator},
                                             {"none", EvalPrior::kNone}};
  return names;
}

namespace {

// One sequence: every tracker from its first clear frame, scored, its files written into dir.
SequenceScores EvaluateSequence(Sequence& seq, const TrackerEvalOptions& o,
                                const std::string& dir) {
  const TrackerOptions& to = o.pipeline.front_end.tracker;
  const std::vector<SequenceFrame>& frames = seq.frames();
  size_t n = frames.size();
  if (o.max_frames > 0) n = std::min(n, static_cast<size_t>(o.max_frames));
  size_t first = 0;
  while (first < n && frames[first].view != View::kClear) ++first;
  if (first >= n) throw InputError(seq.name(), 0, "the person is never clearly visible");
  const std::vector<TrackerTrace> traces = RunTrackers(seq, o, first, n);
  const bool truth_prior = UsesTruthPrior(seq, o);
  JsonWriter json;
  json.Begin()
      .String("sequence", seq.name())
      .Number("frames", n - first)
      .String("prior", seq.ours() && (truth_prior || o.prior == EvalPrior::kEstimator)
                           ? EvalPriorName(o.prior)
                           : "none")
      .Number("prior_sigma_px", truth_prior ? o.prior_sigma_px : 0);
  json.String("options", to.ToString());
  SequenceScores result{seq.name(), static_cast<long>(n - first), {}, TrackerTableHeader()};
  for (const TrackerTrace& r : traces) {
    const TrackerScore s = ScoreTracker(r, frames, first);
    AddTrackerScore(&json, r.name, s);
    result.table += TrackerTableRow(r.name, s);
    result.scores.push_back({r.name, s});
    if (&r == &traces[0]) WriteOcclusionsCsv(s, frames, dir + "/camsonar_occlusions.csv");
  }
  const PceByView pce = CollectPce(traces[0], frames, first);
  result.table += AddPceByView(&json, pce, to.pce_threshold);
  json.End();
  std::ofstream(dir + "/metrics.json") << json.str() << "\n";
  WriteTraceCsv(traces[0], frames, first, dir + "/camsonar_frames.csv");
  WritePceHistogram(pce, to.pce_threshold, dir + "/pce_histogram.png");
  return result;
}

// The sequences asked for, each made when its turn comes (a video is opened once per track).
struct SequenceSource {
  std::string label;  // the sub-folder its files go to
  std::function<std::unique_ptr<Sequence>()> make;
};

std::vector<SequenceSource> Sources(const TrackerEvalOptions& o) {
  std::vector<SequenceSource> out;
  if (!o.mot_gt.empty()) {
    if (o.video.empty()) throw std::invalid_argument("--mot_gt needs --video");
    const auto tracks = std::make_shared<std::map<long, std::vector<MotBox>>>(
        MotTracks(ReadMotGroundTruth(o.mot_gt)));
    std::vector<long> ids = o.ids;
    if (o.all_ids) {
      for (const auto& [id, t] : *tracks)
        if (static_cast<int>(t.size()) >= o.min_frames) ids.push_back(id);
    }
    if (ids.empty()) throw std::invalid_argument("give --id=N or --ids=all (with --min_frames)");
    for (long id : ids) {
      if (!tracks->count(id))
        throw InputError(o.mot_gt, 0, "has no track with id " + std::to_string(id));
      out.push_back({"id" + std::to_string(id), [tracks, id, &o] {
                       return std::make_unique<Sequence>(o.video, tracks->at(id), tracks.get());
                     }});
    }
  } else if (!o.sequences.empty()) {
    std::vector<std::string> dirs;
    for (const auto& e : std::filesystem::directory_iterator(o.sequences))
      if (e.is_directory()) dirs.push_back(e.path().string());
    std::sort(dirs.begin(), dirs.end());
    if (dirs.empty()) throw InputError(o.sequences, 0, "holds no sequence folders");
    for (const std::string& d : dirs)
      out.push_back({std::filesystem::path(d).filename().string(),
                     [d] { return std::make_unique<Sequence>(d); }});
  } else {
    if (o.sequence.empty())
      throw std::invalid_argument("--sequence, --sequences or --mot_gt is required");
    out.push_back({"", [&o] { return std::make_unique<Sequence>(o.sequence); }});
  }
  return out;
}

}  // namespace

std::string EvalTracker(const TrackerEvalOptions& o) {
  std::fprintf(stderr, "  tracker options: %s\n", o.pipeline.front_end.tracker.ToString().c_str());
  const std::vector<SequenceSource> sources = Sources(o);
  OutputDir out(o.out_dir);
  if (sources.size() == 1 && sources[0].label.empty()) {
    std::unique_ptr<Sequence> seq = sources[0].make();
    const SequenceScores r = EvaluateSequence(*seq, o, out.path());
    out.Commit();
    return r.table;
  }
  std::vector<SequenceScores> results;
  for (size_t k = 0; k < sources.size(); ++k) {
    std::fprintf(stderr, "  eval-tracker: sequence %zu / %zu: %s\n", k + 1, sources.size(),
                 sources[k].label.c_str());
    std::filesystem::create_directory(out.File(sources[k].label));
    std::unique_ptr<Sequence> seq = sources[k].make();
    results.push_back(EvaluateSequence(*seq, o, out.File(sources[k].label)));
    results.back().name = sources[k].label;
  }
  const std::string summary = WriteTrackerSummary(results, out.path());
  out.Commit();
  return summary;
}

std::string TrackVideo(const std::string& video, const cv::Rect2d& init, const TrackerOptions& to,
                       const std::string& out_dir) {
  cv::VideoCapture cap(video, cv::CAP_ANY);
  if (!cap.isOpened()) throw InputError(video, 0, "cannot be opened as a video");
  cv::Mat frame;
  if (!cap.read(frame)) throw InputError(video, 0, "has no frames");
  if (!(init.width > 4 && init.height > 4 && init.x >= 0 && init.y >= 0 &&
        init.x + init.width <= frame.cols && init.y + init.height <= frame.rows)) {
    throw std::invalid_argument("--init box is not inside the " + std::to_string(frame.cols) + "x" +
                                std::to_string(frame.rows) + " frame");
  }
  CameraModel cam;
  cam.width = frame.cols;
  cam.height = frame.rows;
  cam.fx = cam.fy = frame.cols;  // unknown intrinsics only scale Q_C
  KcfTracker tracker(to, cam);
  tracker.Init(frame, {init.x + init.width / 2, init.y + init.height / 2, init.width, init.height});
  OutputDir out(out_dir);
  const double fps_in = cap.get(cv::CAP_PROP_FPS) > 0 ? cap.get(cv::CAP_PROP_FPS) : 25.0;
  MjpegAviWriter writer(out.File("overlay.avi"), fps_in, frame.size(), 90);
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
    writer.Write(frame);
    std::snprintf(buf, sizeof buf, "%ld,%.3f,%.3f,%.3f,%.3f,%.5f,%d\n", n, o.box.u, o.box.v,
                  o.box.w, o.box.h, o.pce, static_cast<int>(o.lost));
    csv << buf;
    ++n;
    if (n % 500 == 0) std::fprintf(stderr, "  eval-tracker: frame %ld\n", n);
  } while (cap.read(frame));
  writer.Close();
  csv.close();
  out.Commit();
  std::snprintf(buf, sizeof buf, "%ld frames, %ld lost, %.1f frames/s (updates only)\n", n, lost,
                seconds > 0 ? (n - 1) / seconds : 0.0);
  return buf;
}

}  // namespace camsonar
