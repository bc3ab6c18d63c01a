#include "eval/track_report.h"

#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>

#include "eval/plot.h"
#include "io/csv.h"
#include "io/input_error.h"

namespace camsonar {

TrajectoryWriter::TrajectoryWriter(const std::string& dir, const std::string& name)
    : csv_(dir + "/" + name + ".csv", TrajectoryCsvHeader()), tum_path_(dir + "/" + name + ".tum") {
  tum_ = std::fopen(tum_path_.c_str(), "w");
  if (!tum_) throw InputError(tum_path_, 0, "cannot create file");
}

void TrajectoryWriter::Add(const StateEstimate& e) {
  csv_.Field(e.t, 6).Field(e.x(0), 6).Field(e.x(1), 6).Field(e.x(2), 6);
  csv_.FieldSignificant(e.P(0, 0), 8).FieldSignificant(e.P(1, 1), 8).FieldSignificant(e.P(2, 2), 8);
  csv_.EndRow();
  // The same trajectory in TUM format (t x y z qx qy qz qw), for evo.
  std::fprintf(tum_, "%.6f %.6f %.6f %.6f 0 0 0 1\n", e.t, e.x(0), e.x(1), e.x(2));
}

void TrajectoryWriter::Close() {
  csv_.Close();
  if (!tum_) return;
  const bool failed = std::ferror(tum_) != 0;
  const bool close_failed = std::fclose(tum_) != 0;
  tum_ = nullptr;
  if (failed || close_failed) throw InputError(tum_path_, 0, "write failed (disk full?)");
}

void WriteTrajectory(const EstimatorRun& r, const std::string& dir) {
  TrajectoryWriter w(dir, r.name);
  for (const StateEstimate& e : r.track) w.Add(e);
  w.Close();
}

EstimatorSummary Summarise(const EstimatorRun& r) {
  return {r.name, static_cast<long>(r.track.size()), r.counts, r.seconds, r.smoothing};
}

std::string EstimatorTableHeader() {
  char buf[256];
  std::snprintf(buf, sizeof buf, "%-16s %9s %9s %9s   %9s %9s %9s   %7s  %17s  %8s\n", "estimator",
                "mae_x [m]", "mae_y", "mae_z", "rmse_x", "rmse_y", "rmse_z", "nees",
                "rmse/CRLB x,y,z", "time [s]");
  return buf;
}

std::string EstimatorTableRow(const EstimatorSummary& r, const AxisStats& s) {
  char buf[256];
  std::snprintf(buf, sizeof buf,
                "%-16s %9.4f %9.4f %9.4f   %9.4f %9.4f %9.4f   %7.2f  %5.2f %5.2f %5.2f  %8.3f\n",
                r.name.c_str(), s.mae.x(), s.mae.y(), s.mae.z(), s.rmse.x(), s.rmse.y(), s.rmse.z(),
                s.nees, s.crlb_ratio.x(), s.crlb_ratio.y(), s.crlb_ratio.z(), r.seconds);
  return buf;
}

const std::vector<std::string>& ErrorsCsvHeader() {
  static const std::vector<std::string> header = {
      "estimator", "evaluated",     "mae_x",       "mae_y",        "mae_z",        "rmse_x",
      "rmse_y",    "rmse_z",        "nees",        "crlb_ratio_x", "crlb_ratio_y", "crlb_ratio_z",
      "time_s",    "clock_samples", "clock_mae_x", "clock_mae_y",  "clock_mae_z"};
  return header;
}

void WriteErrorsCsv(const std::vector<EstimatorSummary>& runs, const std::vector<AxisStats>& stats,
                    const std::string& path) {
  CsvWriter csv(path, ErrorsCsvHeader());
  for (size_t i = 0; i < runs.size(); ++i) {
    const AxisStats& s = stats[i];
    csv.Field(runs[i].name).Field(s.n);
    for (const Eigen::Vector3d* v : {&s.mae, &s.rmse}) {
      for (int k = 0; k < 3; ++k) csv.Field((*v)[k], 6);
    }
    csv.Field(s.nees, 4);
    for (int k = 0; k < 3; ++k) csv.Field(s.crlb_ratio[k], 4);
    csv.Field(runs[i].seconds, 6);
    csv.Field(s.clock_n);
    for (int k = 0; k < 3; ++k) csv.Field(s.clock_mae[k], 6);
    csv.EndRow();
  }
  csv.Close();
}

void AddEstimatorMetrics(JsonWriter* json, const EstimatorSummary& r, const AxisStats& s) {
  auto axes = [&](const char* key, const Eigen::Vector3d& v) {
    json->Begin(key).Number("x", v.x()).Number("y", v.y()).Number("z", v.z()).End();
  };
  json->Begin(r.name);
  axes("mean_abs_error_m", s.mae);
  axes("truth_clock_mean_abs_error_m", s.clock_mae);
  axes("rmse_m", s.rmse);
  json->Number("nees_mean", s.nees);
  axes("crlb_ratio", s.crlb_ratio);
  json->String("crlb", r.smoothing ? "smoothing" : "filtering");
  json->Number("estimates", r.estimates).Number("evaluated", s.n);
  json->Number("truth_clock_samples", s.clock_n);
  json->Number("fused", r.counts.fused)
      .Number("gated", r.counts.gated)
      .Number("late_dropped", r.counts.late_dropped);
  json->Number("rejected", r.counts.rejected).Number("restarts", r.counts.restarts);
  json->Number("time_s", r.seconds);
  json->End();
}

void WriteTrackPlots(const std::vector<EstimatorRun>& runs,
                     const std::vector<TruthSample>& truth_samples, const std::string& dir) {
  const TruthTrack truth(truth_samples);
  std::vector<std::vector<Eigen::Vector3d>> truth_at(runs.size());
  for (size_t i = 0; i < runs.size(); ++i)
    for (const StateEstimate& e : runs[i].track) truth_at[i].push_back(truth.At(e.t));
  WriteTrackPlots(runs, truth_at, truth_samples, dir);
}

void WriteTrackPlots(const std::vector<EstimatorRun>& runs,
                     const std::vector<std::vector<Eigen::Vector3d>>& truth_at,
                     const std::vector<TruthSample>& truth_samples, const std::string& dir) {
  const char* axis_names[3] = {"x", "y", "z"};
  const std::map<std::string, cv::Scalar> colours = {{"ekf", {40, 160, 40}},
                                                     {"fixed_lag", {200, 90, 20}},
                                                     {"batch", {30, 30, 220}},
                                                     {"rts", {160, 60, 160}}};
  std::vector<cv::Mat> position_panels, error_panels;
  for (int a = 0; a < 3; ++a) {
    std::vector<Series> pos;
    Series ts{"truth", {0, 0, 0}, {}, {}, {}};
    for (const TruthSample& s : truth_samples) {
      ts.t.push_back(s.t);
      ts.y.push_back(s.position(a));
    }
    pos.push_back(ts);
    std::vector<Series> err;
    for (size_t i = 0; i < runs.size(); ++i) {
      const EstimatorRun& r = runs[i];
      if (!colours.count(r.name) || r.name == "rts") continue;
      Series p{r.name, colours.at(r.name), {}, {}, {}},
          e{r.name + " error +-2 sigma", colours.at(r.name), {}, {}, {}};
      for (size_t j = 0; j < r.track.size(); ++j) {
        const StateEstimate& s = r.track[j];
        p.t.push_back(s.t);
        p.y.push_back(s.x(a));
        const double tv = truth_at[i][j](a);
        if (!std::isfinite(tv)) continue;
        e.t.push_back(s.t);
        e.y.push_back(s.x(a) - tv);
        e.sigma.push_back(std::sqrt(s.P(a, a)));
      }
      pos.push_back(p);
      err.push_back(e);
    }
    position_panels.push_back(PlotPanel(std::string("position ") + axis_names[a] + " (robot frame)",
                                        std::string(axis_names[a]) + " [m]", pos));
    error_panels.push_back(PlotPanel(std::string("error in ") + axis_names[a], "[m]", err));
  }
  WritePanels(position_panels, dir + "/positions.png");
  WritePanels(error_panels, dir + "/errors.png");
}

}  // namespace camsonar
