#include "eval/track_report.h"

#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>

#include "eval/plot.h"
#include "io/csv.h"

namespace camsonar {

void WriteTrajectory(const EstimatorRun& r, const std::string& dir) {
  CsvWriter w(dir + "/" + r.name + ".csv", {"t", "x", "y", "z", "var_x", "var_y", "var_z"});
  for (const StateEstimate& e : r.track) {
    w.Field(e.t, 6).Field(e.x(0), 6).Field(e.x(1), 6).Field(e.x(2), 6);
    w.FieldSignificant(e.P(0, 0), 8).FieldSignificant(e.P(1, 1), 8).FieldSignificant(e.P(2, 2), 8);
    w.EndRow();
  }
  w.Close();
  // The same trajectory in TUM format (t x y z qx qy qz qw), for evo.
  std::ofstream tum(dir + "/" + r.name + ".tum");
  char buf[160];
  for (const StateEstimate& e : r.track) {
    std::snprintf(buf, sizeof buf, "%.6f %.6f %.6f %.6f 0 0 0 1\n", e.t, e.x(0), e.x(1), e.x(2));
    tum << buf;
  }
}

std::string EstimatorTableHeader() {
  char buf[256];
  std::snprintf(buf, sizeof buf, "%-16s %9s %9s %9s   %9s %9s %9s   %7s  %17s  %8s\n", "estimator",
                "mae_x [m]", "mae_y", "mae_z", "rmse_x", "rmse_y", "rmse_z", "nees",
                "rmse/CRLB x,y,z", "time [s]");
  return buf;
}

std::string EstimatorTableRow(const EstimatorRun& r, const AxisStats& s) {
  char buf[256];
  std::snprintf(buf, sizeof buf,
                "%-16s %9.4f %9.4f %9.4f   %9.4f %9.4f %9.4f   %7.2f  %5.2f %5.2f %5.2f  %8.3f\n",
                r.name.c_str(), s.mae.x(), s.mae.y(), s.mae.z(), s.rmse.x(), s.rmse.y(), s.rmse.z(),
                s.nees, s.crlb_ratio.x(), s.crlb_ratio.y(), s.crlb_ratio.z(), r.seconds);
  return buf;
}

void AddEstimatorMetrics(JsonWriter* json, const EstimatorRun& r, const AxisStats& s) {
  auto axes = [&](const char* key, const Eigen::Vector3d& v) {
    json->Begin(key).Number("x", v.x()).Number("y", v.y()).Number("z", v.z()).End();
  };
  json->Begin(r.name);
  axes("mean_abs_error_m", s.mae);
  axes("rmse_m", s.rmse);
  json->Number("nees_mean", s.nees);
  axes("crlb_ratio", s.crlb_ratio);
  json->String("crlb", r.smoothing ? "smoothing" : "filtering");
  json->Number("estimates", r.track.size()).Number("evaluated", s.n);
  json->Number("fused", r.counts.fused)
      .Number("gated", r.counts.gated)
      .Number("late_dropped", r.counts.late_dropped);
  json->Number("rejected", r.counts.rejected).Number("time_s", r.seconds);
  json->End();
}

void WriteTrackPlots(const std::vector<EstimatorRun>& runs,
                     const std::vector<TruthSample>& truth_samples, const std::string& dir) {
  const TruthTrack truth(truth_samples);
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
    for (const EstimatorRun& r : runs) {
      if (!colours.count(r.name) || r.name == "rts") continue;
      Series p{r.name, colours.at(r.name), {}, {}, {}},
          e{r.name + " error +-2 sigma", colours.at(r.name), {}, {}, {}};
      for (const StateEstimate& s : r.track) {
        p.t.push_back(s.t);
        p.y.push_back(s.x(a));
        const double tv = truth.At(s.t)(a);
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
