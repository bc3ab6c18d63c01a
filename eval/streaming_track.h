// `track` on a measurement log too long to hold (hours): the log, the truth, the estimators'
// outputs and their scores all stream, so memory is bounded by the estimators' windows (the
// EKF's history, the fixed-lag smoother's lag, the bound's lookahead), not by the log's length.
// Only the estimators that run online can do this: the paper's EKF and the fixed-lag smoother.
// RTS and the batch smoother need the whole run (the in-memory path of apps/track_command.cc).
//
// The outputs equal the in-memory path's: the same trajectory files byte for byte, the same
// errors and NEES, and the Cramer-Rao ratio from CramerRaoBoundStream (the filtering bound
// exact, the smoothing bound over a lookahead; see estimator/crlb.h).
#pragma once

#include <functional>
#include <string>
#include <vector>

#include "estimator/estimator_runs.h"
#include "eval/estimator_metrics.h"
#include "eval/track_report.h"

namespace camsonar {

struct StreamingTrackOptions {
  std::string measurements;  // measurements.csv
  std::string truth;         // truth.csv, or "" for none
  std::string out_dir;       // trajectories, the measurement log's copy and plots go here
  EstimatorRunOptions estimators;
  bool plots = true;
  // The smoothing bound's lookahead (raised to the fixed-lag window plus 1 s when that is
  // longer, so that every estimate is scored before the bound at its time is released).
  double bound_lookahead_s = 30;
  // At most this many estimates per estimator are kept for the plots (evenly thinned).
  size_t plot_points = 20000;
  // Called now and then with the fraction of the log read and the log's time.
  std::function<void(double fraction, double log_t)> progress;
};

// Median and 99th percentile of the fixed-lag smoother's step times over a stretch of the log.
struct StepTimes {
  long steps = 0;
  double median_ms = 0, p99_ms = 0;
};

struct StreamingTrackResult {
  std::vector<EstimatorSummary> estimators;
  std::vector<AxisStats> stats;  // beside estimators
  long measurements = 0, truth_samples = 0, bound_left_out = 0;
  StepTimes fixed_lag_first_10min, fixed_lag_last_10min;  // of the log's time
  size_t fixed_lag_max_window = 0;
};

// True when every estimator asked for can run online (ekf, fixed_lag).
bool CanStream(const EstimatorRunOptions& options);

StreamingTrackResult StreamTrack(const StreamingTrackOptions& options, const SensorSuite& sensors);

}  // namespace camsonar
