// `camsonar track`: one measurement log fed to every estimator; trajectories, metrics, plots.
#pragma once

#include <set>
#include <string>

#include "problems/motion_model.h"
#include "problems/trajectory_problem.h"

namespace camsonar {

struct TrackOptions {
  std::string run_dir;       // a run (measurements.csv, or frames for the front ends)
  std::string measurements;  // or a measurement log ...
  std::string truth;         // ... with optional truth.csv ...
  std::string config;       // ... and the run.yaml that gives the sensors (default: beside the log)
  std::string sonar_model;  // for runs whose sonar readings must be localised
  std::string sigma_3d = "propagated";  // the prior's scale uncertainty: propagated or paper
  std::string tracker_options;  // YAML of TrackerOptions for runs with frames; empty: defaults
  std::string out_dir;
  std::set<std::string> estimators = {"ekf", "rts", "fixed_lag", "batch"};
  bool camera = true, sonar = true;
  MotionModel motion = MotionModel::kRandomWalk;
  double q = -1;  // <= 0: 0.25 m^2/s (random walk) or 0.05 m^2/s^3 (constant velocity)
  double lag_s = 2.0;
  double gate_probability = 0.9999;
  double history_s = 2.0;
  std::string loss =
      "none";  // robust loss on the smoothers' measurement residuals: none, huber, cauchy
  double loss_scale = 2.0;  // in sigmas
  bool plots = true;
};

struct TrackResult {
  std::string table;  // per-axis errors beside the paper's Table 1
};

TrackResult Track(const TrackOptions& options);

}  // namespace camsonar
