// `camsonar eval-tracker`: our tracker beside OpenCV's KCF, CSRT and MOSSE on the same frames.
#pragma once

#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "eval/pipeline_options.h"

namespace camsonar {

// Our runs: the tracker's prior. kTruth: the truth blurred by prior_sigma_px (0: no prior);
// kEstimator: the sonar localiser and the paper's EKF, as `camsonar track` runs them; kNone.
enum class EvalPrior { kTruth, kEstimator, kNone };
const EnumNames<EvalPrior>& EvalPriorNames();  // truth, estimator, none
inline const char* EvalPriorName(EvalPrior p) { return NameOf(EvalPriorNames(), p); }

struct TrackerEvalOptions {
  std::string sequence;   // one of our runs (with truth.csv) or an OTB sequence
  std::string sequences;  // or a folder of them, each evaluated and summarised
  std::string video;      // or a video with MOTChallenge ground truth ...
  std::string mot_gt;
  std::vector<long> ids;  // ... of these tracks, or every one of at least min_frames boxes
  bool all_ids = false;
  int min_frames = 50;
  std::string out_dir;
  EvalPrior prior = EvalPrior::kTruth;
  double prior_sigma_px = 10;
  std::string sonar_model;   // for the estimator's prior
  int max_frames = 0;        // 0: all
  bool peers = true;         // also run OpenCV's KCF, CSRT and MOSSE
  PipelineOptions pipeline;  // the tracker's options; the front ends' for the estimator's prior
};

std::string EvalTracker(const TrackerEvalOptions& options);

// A plain video without ground truth: our tracker from `init` (x, y, w, h of the top-left
// corner and size), written to out_dir/overlay.avi (box green when tracked, red when lost, PCE
// and the lost flag in the corner) with out_dir/frames.csv (frame, u, v, w, h, pce, lost).
std::string TrackVideo(const std::string& video, const cv::Rect2d& init,
                       const TrackerOptions& tracker_options, const std::string& out_dir);

}  // namespace camsonar
