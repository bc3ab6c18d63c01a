#include "apps/track_command.h"

#include <Eigen/LU>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>

#include "apps/front_end.h"
#include "apps/plot.h"
#include "estimator/batch_smoother.h"
#include "estimator/crlb.h"
#include "estimator/ekf.h"
#include "estimator/fixed_lag_smoother.h"
#include "estimator/rts.h"
#include "io/csv.h"
#include "io/input_error.h"
#include "io/json_writer.h"
#include "io/run.h"
#include "sonar/sonar_gpr_model.h"
#include "sonar/sonar_localiser.h"

namespace camsonar {
namespace {

using Clock = std::chrono::steady_clock;
double Since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

// Linear interpolation in the truth; NaN outside it.
class TruthTrack {
 public:
  explicit TruthTrack(const std::vector<TruthSample>& s) : s_(s) {}
  bool empty() const { return s_.empty(); }
  Eigen::Vector3d At(double t) const {
    if (s_.empty() || t < s_.front().t - 1e-9 || t > s_.back().t + 1e-9)
      return Eigen::Vector3d::Constant(std::nan(""));
    auto it = std::lower_bound(s_.begin(), s_.end(), t,
                               [](const TruthSample& a, double v) { return a.t < v; });
    if (it == s_.end()) return s_.back().position;
    if (std::abs(it->t - t) < 1e-9 || it == s_.begin()) return it->position;
    const TruthSample& b = *it;
    const TruthSample& a = *(it - 1);
    const double f = (t - a.t) / (b.t - a.t);
    return (1 - f) * a.position + f * b.position;
  }
  Eigen::Vector3d Velocity(double t) const { return (At(t + 0.02) - At(t - 0.02)) / 0.04; }

 private:
  const std::vector<TruthSample>& s_;
};

struct EstimatorRun {
  std::string name;
  std::vector<StateEstimate> track;
  EstimatorCounts counts;
  double seconds = 0;
  bool smoothing = false;  // which Cramer-Rao bound it is held to
};

struct AxisStats {
  Eigen::Vector3d mae = Eigen::Vector3d::Constant(std::nan("")), rmse = mae, crlb_ratio = mae;
  double nees = std::nan("");
  long n = 0;
};

AxisStats Evaluate(const EstimatorRun& r, const TruthTrack& truth, const CramerRaoBounds* bounds) {
  AxisStats s;
  if (truth.empty()) return s;
  std::map<double, size_t> bound_index;
  if (bounds)
    for (size_t i = 0; i < bounds->t.size(); ++i) bound_index[bounds->t[i]] = i;
  Eigen::Vector3d abs = Eigen::Vector3d::Zero(), sq = abs, bound = abs;
  double nees = 0;
  long nb = 0;
  for (const StateEstimate& e : r.track) {
    const Eigen::Vector3d t = truth.At(e.t);
    if (!t.allFinite()) continue;
    const Eigen::Vector3d err = e.x.head<3>() - t;
    abs += err.cwiseAbs();
    sq += err.cwiseProduct(err);
    nees += err.dot(Eigen::Matrix3d(e.P.topLeftCorner<3, 3>()).inverse() * err);
    ++s.n;
    if (bounds) {
      const auto it = bound_index.find(e.t);
      if (it != bound_index.end()) {
        const StateMatrix& B =
            r.smoothing ? bounds->smoothing[it->second] : bounds->filtering[it->second];
        bound += B.diagonal().head<3>();
        ++nb;
      }
    }
  }
  if (s.n == 0) return s;
  s.mae = abs / s.n;
  s.rmse = (sq / s.n).cwiseSqrt();
  s.nees = nees / s.n;
  if (nb > 0) s.crlb_ratio = s.rmse.cwiseQuotient((bound / nb).cwiseSqrt());
  return s;
}

void WriteTrack(const EstimatorRun& r, const std::string& dir) {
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

TrajectorySolveOptions SolveOptions(const TrackOptions& o, TrajectorySolveOptions base) {
  if (o.loss == "huber") {
    base.loss = RobustLoss::kHuber;
  } else if (o.loss == "cauchy") {
    base.loss = RobustLoss::kCauchy;
  } else if (o.loss != "none") {
    throw std::invalid_argument("--loss must be none, huber or cauchy");
  }
  base.loss_scale = o.loss_scale;
  return base;
}

}  // namespace

TrackResult Track(const TrackOptions& o) {
  // The one measurement log, and what it needs.
  RunConfig config;
  std::vector<Measurement> log;
  std::vector<TruthSample> truth_samples;
  std::string front_end = "measurement log";
  SonarLocaliserStats sonar_stats;
  FrontEndStats fe_stats;
  bool ran_sonar = false, ran_camera = false;
  if (!o.run_dir.empty()) {
    const camsonar::Run run = LoadRun(o.run_dir);
    config = run.config;
    truth_samples = run.truth;
    if (run.has_measurements) {
      log = run.measurements;
    } else {
      const TrackerOptions to =
          o.tracker_options.empty() ? TrackerOptions() : TrackerOptions::Load(o.tracker_options);
      log = RunFrontEnds(run, o.sonar_model, to, o.camera, o.sonar, &fe_stats, o.sigma_3d);
      sonar_stats = fe_stats.sonar;
      ran_sonar = o.sonar;
      ran_camera = o.camera;
      front_end = std::string(o.camera ? "vision tracker" : "") +
                  (o.camera && o.sonar ? " + " : "") + (o.sonar ? "sonar GPR localiser" : "");
    }
  } else {
    if (o.measurements.empty())
      throw std::invalid_argument("give --run, or --measurements (with --truth)");
    const std::string cfg =
        o.config.empty()
            ? (std::filesystem::path(o.measurements).parent_path() / "run.yaml").string()
            : o.config;
    config = ReadRunConfig(cfg);
    log = ReadMeasurementLog(o.measurements);
    if (!o.truth.empty()) truth_samples = ReadTruthCsv(o.truth);
  }
  if (log.empty())
    throw InputError(o.run_dir.empty() ? o.measurements : o.run_dir, 0, "no measurements to track");

  SensorSuite sensors = SensorSuite::FromModels(config.camera, config.sonar);
  sensors.Enable(o.camera, o.sonar);
  EstimatorOptions eo;
  eo.motion.model = o.motion;
  eo.motion.q = o.q > 0 ? o.q : (o.motion == MotionModel::kRandomWalk ? 0.25 : 0.05);
  eo.initial_position = config.initial_position;
  eo.gate_probability = o.gate_probability;
  eo.history_s = o.history_s;

  std::vector<EstimatorRun> runs;
  auto want = [&](const char* n) { return o.estimators.count(n) > 0; };
  auto t0 = Clock::now();
  Ekf ekf(sensors, eo);
  for (const Measurement& m : log) ekf.Add(m);
  const double ekf_s = Since(t0);
  if (want("ekf")) runs.push_back({"ekf", ekf.Filtered(), ekf.counts(), ekf_s, false});
  std::vector<StateEstimate> rts;
  if (want("rts") || want("batch")) {
    t0 = Clock::now();
    rts = RtsSmooth(ekf.steps(), eo.motion);
    if (want("rts")) runs.push_back({"rts", rts, ekf.counts(), Since(t0), true});
  }
  if (want("batch")) {
    t0 = Clock::now();
    BatchResult b = BatchSmooth(ekf.steps(), rts, sensors, eo, SolveOptions(o, {}));
    runs.push_back({"batch", std::move(b.estimates), ekf.counts(), Since(t0), true});
  }
  if (want("fixed_lag")) {
    t0 = Clock::now();
    FixedLagSmoother fl(sensors, eo, o.lag_s,
                        SolveOptions(o, FixedLagSmoother::FastSolveOptions()));
    for (const Measurement& m : log) fl.Add(m);
    fl.Finish();
    const double s = Since(t0);
    runs.push_back({"fixed_lag", fl.lagged(), fl.counts(), s, true});
    runs.push_back({"fixed_lag_head", fl.head(), fl.counts(), s, false});
  }

  const TruthTrack truth(truth_samples);
  std::unique_ptr<CramerRaoBounds> bounds;
  if (!truth.empty()) {
    bounds = std::make_unique<CramerRaoBounds>(ComputeCramerRaoBounds(
        log,
        [&](double t) {
          StateVector x = StateVector::Zero(eo.motion.dim());
          x.head<3>() = truth.At(t);
          if (eo.motion.dim() == 6) x.tail<3>() = truth.Velocity(t);
          if (!x.allFinite()) x.head<3>() = config.initial_position;
          return x;
        },
        sensors, eo));
  }

  OutputDir out(o.out_dir);
  WriteMeasurementLog(log, out.File("measurements.csv"));
  if (!fe_stats.per_frame.empty()) WriteTrackerFrames(fe_stats.per_frame, out.File("tracker.csv"));
  JsonWriter json;
  json.Begin()
      .String("front_end", front_end)
      .String("motion", MotionName(eo.motion.model))
      .Number("q", eo.motion.q);
  json.Number("lag_s", o.lag_s)
      .Number("measurements", log.size())
      .Number("truth_samples", truth_samples.size());
  json.String("sensors", std::string(o.camera ? "camera" : "") + (o.camera && o.sonar ? "," : "") +
                             (o.sonar ? "sonar" : ""));
  json.String("loss", o.loss);
  if (ran_sonar) {
    json.Begin("sonar_front_end")
        .Number("readings", sonar_stats.readings)
        .Number("fixes", sonar_stats.fixes)
        .Number("dropped_outliers", sonar_stats.dropped_outliers)
        .Number("too_few_echoes", sonar_stats.too_few_echoes)
        .Number("unverified", sonar_stats.unverified)
        .End();
  }
  if (ran_camera) {
    json.Begin("vision_front_end")
        .Number("frames", fe_stats.frames)
        .Number("camera_measurements", fe_stats.camera_measurements)
        .Number("lost_frames", fe_stats.lost_frames)
        .Number("redetections", fe_stats.redetections)
        .Number("prior_resets", fe_stats.prior_resets)
        .String("sigma_3d", o.sigma_3d)
        .Number("scale_abs_rel_error", fe_stats.scale_error)
        .Number("centre_error_px", fe_stats.centre_error_px)
        .Number("scored_frames", fe_stats.scored_frames)
        .Number("fps",
                fe_stats.tracker_seconds > 0 ? fe_stats.frames / fe_stats.tracker_seconds : 0)
        .End();
  }
  json.Begin("estimators");
  std::string table;
  char buf[256];
  std::snprintf(buf, sizeof buf, "%-16s %9s %9s %9s   %9s %9s %9s   %7s  %17s  %8s\n", "estimator",
                "mae_x [m]", "mae_y", "mae_z", "rmse_x", "rmse_y", "rmse_z", "nees",
                "rmse/CRLB x,y,z", "time [s]");
  table += buf;
  std::map<std::string, AxisStats> stats;
  for (const EstimatorRun& r : runs) {
    WriteTrack(r, out.path());
    const AxisStats s = Evaluate(r, truth, bounds.get());
    stats[r.name] = s;
    auto axes = [&](const char* key, const Eigen::Vector3d& v) {
      json.Begin(key).Number("x", v.x()).Number("y", v.y()).Number("z", v.z()).End();
    };
    json.Begin(r.name);
    axes("mean_abs_error_m", s.mae);
    axes("rmse_m", s.rmse);
    json.Number("nees_mean", s.nees);
    axes("crlb_ratio", s.crlb_ratio);
    json.String("crlb", r.smoothing ? "smoothing" : "filtering");
    json.Number("estimates", r.track.size()).Number("evaluated", s.n);
    json.Number("fused", r.counts.fused)
        .Number("gated", r.counts.gated)
        .Number("late_dropped", r.counts.late_dropped);
    json.Number("rejected", r.counts.rejected).Number("time_s", r.seconds);
    json.End();
    std::snprintf(buf, sizeof buf,
                  "%-16s %9.4f %9.4f %9.4f   %9.4f %9.4f %9.4f   %7.2f  %5.2f %5.2f %5.2f  %8.3f\n",
                  r.name.c_str(), s.mae.x(), s.mae.y(), s.mae.z(), s.rmse.x(), s.rmse.y(),
                  s.rmse.z(), s.nees, s.crlb_ratio.x(), s.crlb_ratio.y(), s.crlb_ratio.z(),
                  r.seconds);
    table += buf;
  }
  json.End().End();
  std::ofstream(out.File("metrics.json")) << json.str() << "\n";
  table +=
      "paper, Table 1 (mean abs error, m):  SI(C+U) x 0.144 y 0.1062 z 0.1085;  SO(C+U) x 0.0752 y "
      "0.0378 z 0.1167;\n"
      "                                     SO(C) x 1.165 y 0.1169 z 0.2679;  SO(U) x 0.1413 y "
      "0.1364 z 0.4366\n";

  if (o.plots && !truth.empty()) {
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
      position_panels.push_back(
          PlotPanel(std::string("position ") + axis_names[a] + " (robot frame)",
                    std::string(axis_names[a]) + " [m]", pos));
      error_panels.push_back(PlotPanel(std::string("error in ") + axis_names[a], "[m]", err));
    }
    WritePanels(position_panels, out.File("positions.png"));
    WritePanels(error_panels, out.File("errors.png"));
  }
  out.Commit();
  return {table};
}

}  // namespace camsonar
