// `camsonar eval-tracker`: our tracker beside OpenCV's KCF, CSRT and MOSSE on the same frames.
#pragma once

#include <string>

namespace camsonar {

struct TrackerEvalOptions {
  std::string
      sequence;  // one of our runs (with truth.csv) or an OTB sequence (img/, groundtruth_rect.txt)
  std::string out_dir;
  std::string tracker_options;  // YAML of TrackerOptions; empty: defaults
  double prior_sigma_px = 10;   // our runs: a prior from the truth with this spread (0: no prior)
  int max_frames = 0;           // 0: all
  bool peers = true;            // also run OpenCV's KCF, CSRT and MOSSE
};

std::string EvalTracker(const TrackerEvalOptions& options);

}  // namespace camsonar
