// `camsonar track`: one measurement log fed to every estimator; trajectories, metrics, plots.
#pragma once

#include <string>
#include <vector>

#include "eval/pipeline_options.h"
#include "io/run.h"

namespace camsonar {

struct TrackOptions {
  std::string run_dir;       // a run (measurements.csv, or frames for the front ends)
  std::string measurements;  // or a measurement log ...
  std::string truth;         // ... with optional truth.csv ...
  std::string run_yaml;      // ... and the run.yaml that gives the sensors (default: beside it)
  std::string sonar_model;   // for runs whose sonar readings must be localised
  std::string out_dir;
  std::string calibration;   // calibration.yaml (camsonar calibrate) applied over run.yaml
  PipelineOptions pipeline;  // front ends, estimators, steering (--config and flags)
  bool plots = true;
  // A measurement log (--measurements, or a run holding only one) tracked by estimators that
  // run online (ekf, fixed_lag) streams in bounded memory; false holds everything in memory.
  bool stream = true;
};

struct TrackResult {
  std::string table;  // per-axis errors beside the paper's Table 1
};

TrackResult Track(const TrackOptions& options);

// The one measurement log `track` would fuse (the run's own, or its front ends' on its frames
// and readings), with the run's config and truth, the calibration file applied.
struct RunMeasurements {
  RunConfig config;
  std::vector<Measurement> log;
  std::vector<TruthSample> truth;
  // The camera's measurements came from the vision tracker, started on the box the config's
  // extrinsics project from person.initial_position.
  bool camera_from_tracker = false;
};
RunMeasurements LoadRunMeasurements(const TrackOptions& options);

}  // namespace camsonar
