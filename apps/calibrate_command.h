// `camsonar calibrate`: extrinsics, time offset and noise levels from a recorded run
// (estimator/calibration.h), written as calibration.yaml, metrics.json and report.png.
#pragma once

#include <string>

#include "apps/track_command.h"

namespace camsonar {

struct CalibrateCommandOptions {
  TrackOptions input;  // run_dir or measurements (+ run_yaml), calibration, pipeline
  std::string params = "extrinsics,time_offset,noise";
  std::string truth = "ignore";  // use | ignore
  // initial_box | none | auto (initial_box where the tracker ran on the run's frames)
  std::string anchor = "auto";
  std::string out_dir;
};

// The table printed; throws InputError / std::invalid_argument on bad input (exit 2).
std::string RunCalibrate(const CalibrateCommandOptions& options);

}  // namespace camsonar
