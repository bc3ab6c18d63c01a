// track's outputs per estimator: the trajectory (CSV with variances, and TUM for evo), its
// metrics (JSON and a terminal table row), and the position and error plots over all of them.
#pragma once

#include <string>
#include <vector>

#include "estimator/estimator_runs.h"
#include "eval/estimator_metrics.h"
#include "io/csv.h"
#include "io/json_writer.h"

namespace camsonar {

// DIR/NAME.csv (t, x, y, z, var_x, var_y, var_z) and DIR/NAME.tum (t x y z qx qy qz qw).
void WriteTrajectory(const EstimatorRun& run, const std::string& dir);
// The same files one estimate at a time.
class TrajectoryWriter {
 public:
  TrajectoryWriter(const std::string& dir, const std::string& name);
  void Add(const StateEstimate& e);
  void Close();  // throws InputError when a disk write failed

 private:
  CsvWriter csv_;
  std::string tum_path_;
  std::FILE* tum_ = nullptr;
};

// What the table and metrics.json say of one estimator besides its errors.
struct EstimatorSummary {
  std::string name;
  long estimates = 0;
  EstimatorCounts counts;
  double seconds = 0;
  bool smoothing = false;
};
EstimatorSummary Summarise(const EstimatorRun& run);

std::string EstimatorTableHeader();
std::string EstimatorTableRow(const EstimatorSummary& run, const AxisStats& s);
void AddEstimatorMetrics(JsonWriter* json, const EstimatorSummary& run, const AxisStats& s);
// errors.csv: one row per estimator (docs/run-format.md), what studies aggregate.
const std::vector<std::string>& ErrorsCsvHeader();
void WriteErrorsCsv(const std::vector<EstimatorSummary>& runs, const std::vector<AxisStats>& stats,
                    const std::string& path);

// positions.png (each axis, truth and estimators) and errors.png (error with +-2 sigma).
void WriteTrackPlots(const std::vector<EstimatorRun>& runs,
                     const std::vector<TruthSample>& truth_samples, const std::string& dir);
// The same from (possibly thinned) tracks with the truth at each estimate's time beside them:
// truth_at[i][j] is the true position at runs[i].track[j].t.
void WriteTrackPlots(const std::vector<EstimatorRun>& runs,
                     const std::vector<std::vector<Eigen::Vector3d>>& truth_at,
                     const std::vector<TruthSample>& truth_line, const std::string& dir);

}  // namespace camsonar
