// track's outputs per estimator: the trajectory (CSV with variances, and TUM for evo), its
// metrics (JSON and a terminal table row), and the position and error plots over all of them.
#pragma once

#include <string>
#include <vector>

#include "estimator/estimator_runs.h"
#include "eval/estimator_metrics.h"
#include "io/json_writer.h"

namespace camsonar {

// DIR/NAME.csv (t, x, y, z, var_x, var_y, var_z) and DIR/NAME.tum (t x y z qx qy qz qw).
void WriteTrajectory(const EstimatorRun& run, const std::string& dir);

std::string EstimatorTableHeader();
std::string EstimatorTableRow(const EstimatorRun& run, const AxisStats& s);
void AddEstimatorMetrics(JsonWriter* json, const EstimatorRun& run, const AxisStats& s);

// positions.png (each axis, truth and estimators) and errors.png (error with +-2 sigma).
void WriteTrackPlots(const std::vector<EstimatorRun>& runs,
                     const std::vector<TruthSample>& truth_samples, const std::string& dir);

}  // namespace camsonar
