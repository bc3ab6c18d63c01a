#include "eval/calibration_report.h"

#include <ceres/rotation.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>

#include "eval/plot.h"
#include "io/json_writer.h"

namespace camsonar {

namespace {

constexpr double kDeg = 180.0 / M_PI;

bool Used(const CalibrationResult& r, int i) { return r.estimated[i] && !r.held[i]; }

// A parameter in the units people read: degrees, metres, seconds; the noise levels as the
// factor exp(log) with its deviation by the delta method.
bool IsLog(int i) { return i >= kLogQ && i <= kLogSonarScale; }
double Shown(int i, double v) {
  if (i <= kRotZ) return v * kDeg;
  if (IsLog(i)) return std::exp(v);
  return v;
}
double ShownSd(int i, double value, double sd) {
  if (i <= kRotZ) return sd * kDeg;
  if (IsLog(i)) return std::exp(value) * sd;
  return sd;
}
// metrics.json's unit: the parameter's own (radians, log of a factor).
const char* StoredUnit(int i) {
  if (i <= kRotZ) return "rad";
  if (i <= kTransZ || i >= kSonarOriginX) return "m";
  if (i == kTimeOffset) return "s";
  return "log";
}
const char* Unit(int i) {
  if (i <= kRotZ) return "deg";
  if (i <= kTransZ || i >= kSonarOriginX) return "m";
  if (i == kTimeOffset) return "s";
  if (i == kLogQ) return "q";
  return "x";
}

}  // namespace

CalibrationFile CalibrationFileOf(const CalibrationResult& r) {
  CalibrationFile f;
  bool extrinsics = false;
  for (int i = kRotX; i <= kTransZ; ++i) extrinsics = extrinsics || Used(r, i);
  if (extrinsics) {
    f.has_extrinsics = true;
    f.R_cam_robot = r.R_cam_robot;
    f.t_cam_robot = r.t_cam_robot;
  }
  if (Used(r, kTimeOffset)) {
    f.has_time_offset = true;
    f.time_offset_s = r.time_offset_s;
  }
  if (Used(r, kLogQ)) f.q = r.q;
  if (Used(r, kLogCameraScale) || Used(r, kLogSonarScale)) {
    f.has_scales = true;
    f.camera_scale = r.camera_scale;
    f.sonar_scale = r.sonar_scale;
  }
  if (Used(r, kSonarOriginX) || Used(r, kSonarOriginY) || Used(r, kSonarOriginZ)) {
    f.has_receivers = true;
    f.receivers = r.receivers;
  }
  return f;
}

CalibrationErrors ErrorsAgainst(const CalibrationResult& r, const CalibrationFile& t) {
  CalibrationErrors e;
  const Eigen::Matrix<double, 3, 3, Eigen::ColMajor> D = r.R_cam_robot * t.R_cam_robot.transpose();
  Eigen::Vector3d aa;
  ceres::RotationMatrixToAngleAxis(D.data(), aa.data());
  e.rotation_deg = aa.norm() * kDeg;
  e.translation_m = (r.t_cam_robot - t.t_cam_robot).norm();
  e.translation_axis_m = r.t_cam_robot.z() - t.t_cam_robot.z();
  if (r.t_cam_robot_anchored_truth.allFinite())
    e.translation_anchored_m = (r.t_cam_robot - r.t_cam_robot_anchored_truth).norm();
  e.time_offset_s = r.time_offset_s - t.time_offset_s;
  if (t.q > 0) e.q_ratio = r.q / t.q;
  e.camera_scale_ratio = r.camera_scale / t.camera_scale;
  e.sonar_scale_ratio = r.sonar_scale / t.sonar_scale;
  if (t.has_receivers) {
    SonarArray found, truth;
    found.receivers = r.receivers;
    truth.receivers = t.receivers;
    e.sonar_origin_m = (found.Origin() - truth.Origin()).norm();
  }
  return e;
}

std::string FormatCalibration(const CalibrationResult& r, const CalibrationVector* truth) {
  std::string out;
  char buf[256];
  std::snprintf(buf, sizeof buf, "%-17s %12s %12s %12s %12s  %s\n", "parameter", "value", "sd",
                truth ? "bound" : "", truth ? "true" : "", "unit");
  out += buf;
  for (int i = 0; i < kNumCalibrationParameters; ++i) {
    const char* state = r.anchored[i]     ? "  (from the initial box's anchor)"
                        : !r.estimated[i] ? "  (not estimated)"
                        : r.held[i]       ? "  (held: see warnings)"
                                          : "";
    std::snprintf(buf, sizeof buf, "%-17s %12.5g %12.3g", CalibrationParameterName(i),
                  Shown(i, r.value(i)), ShownSd(i, r.value(i), r.std_dev(i)));
    out += buf;
    if (truth) {
      std::snprintf(buf, sizeof buf, " %12.3g %12.5g", ShownSd(i, (*truth)(i), r.bound(i)),
                    Shown(i, (*truth)(i)));
      out += buf;
    } else {
      out += std::string(26, ' ');
    }
    out += std::string("  ") + Unit(i) + state + "\n";
  }
  for (const std::string& w : r.warnings) out += "warning: " + w + "\n";
  if (std::isfinite(r.consistent_camera_scale)) {
    std::snprintf(buf, sizeof buf,
                  "against the truth, the EKF is consistent (NEES 3) with the camera's logged "
                  "covariance x %.3g (at the motion model's q)\n",
                  r.consistent_camera_scale);
    out += buf;
  }
  return out;
}

void WriteCalibrationMetrics(const CalibrationResult& r, const CalibrationVector* truth,
                             const CalibrationFile* truth_file, double seconds,
                             const std::string& path) {
  JsonWriter j;
  j.Begin();
  j.Begin("parameters");
  for (int i = 0; i < kNumCalibrationParameters; ++i) {
    j.Begin(CalibrationParameterName(i));
    j.Number("value", r.value(i)).Number("sd", r.std_dev(i)).Number("sd_white", r.white_std_dev(i));
    j.String("unit", StoredUnit(i));
    j.String("status", r.anchored[i]     ? "derived from the initial box's anchor"
                       : !r.estimated[i] ? "not estimated"
                       : r.held[i]       ? "held at prior"
                                         : "estimated");
    if (truth) j.Number("true", (*truth)(i)).Number("crlb", r.bound(i));
    j.End();
  }
  j.End();
  j.Begin("calibration");
  j.Number("time_offset_s", r.time_offset_s).Number("q", r.q);
  j.Number("camera_scale", r.camera_scale).Number("sonar_scale", r.sonar_scale);
  j.End();
  j.Number("consistent_camera_scale", r.consistent_camera_scale);
  if (truth_file) {
    const CalibrationErrors e = ErrorsAgainst(r, *truth_file);
    j.Begin("errors")
        .Number("rotation_deg", e.rotation_deg)
        .Number("translation_m", e.translation_m)
        .Number("translation_axis_m", e.translation_axis_m)
        .Number("translation_anchored_m", e.translation_anchored_m)
        .Number("time_offset_s", e.time_offset_s)
        .Number("q_ratio", e.q_ratio)
        .Number("camera_scale_ratio", e.camera_scale_ratio)
        .Number("sonar_scale_ratio", e.sonar_scale_ratio)
        .Number("sonar_origin_m", e.sonar_origin_m)
        .End();
  }
  j.Begin("observability").Number("rank", r.rank).Number("long_run_lags", r.hac_lags);
  for (size_t k = 0; k < r.scaled_information_eigenvalues.size(); ++k)
    j.Number("eigenvalue_" + std::to_string(k), r.scaled_information_eigenvalues[k]);
  j.End();
  j.Begin("warnings");
  for (size_t k = 0; k < r.warnings.size(); ++k) j.String(std::to_string(k), r.warnings[k]);
  j.End();
  j.Number("rounds", r.rounds)
      .Number("likelihood_evaluations", r.likelihood_evaluations)
      .Number("batch_iterations", r.batch_iterations)
      .Number("log_likelihood_before", r.log_likelihood_before)
      .Number("log_likelihood", r.log_likelihood)
      .Number("batch_final_cost", r.batch_cost)
      .Number("seconds", seconds);
  j.End();
  std::ofstream(path) << j.str() << "\n";
}

void WriteCalibrationPlot(const CalibrationResult& r, const std::string& path) {
  std::vector<cv::Mat> panels;
  for (Sensor s : {Sensor::kCamera, Sensor::kSonar}) {
    Series before{"before", cv::Scalar(40, 40, 200), {}, {}, {}},
        after{"after", cv::Scalar(0, 150, 0), {}, {}, {}};
    for (const CalibrationResult::Residual& x : r.residuals) {
      if (x.sensor != s) continue;
      before.t.push_back(x.t);
      before.y.push_back(std::min(x.before, 20.0));
      after.t.push_back(x.t);
      after.y.push_back(std::min(x.after, 20.0));
    }
    if (before.t.empty()) continue;
    panels.push_back(PlotPanel(std::string(s == Sensor::kCamera ? "camera" : "sonar") +
                                   ": whitened innovation norm (sigmas, capped at 20) before and "
                                   "after calibration",
                               "sigma", {before, after}));
  }
  if (!r.offset_profile.empty()) {
    Series p{"log-likelihood", cv::Scalar(150, 0, 150), {}, {}, {}};
    for (const auto& [d, L] : r.offset_profile) {
      p.t.push_back(d);
      p.y.push_back(L);
    }
    panels.push_back(PlotPanel("time offset: profile of the log-likelihood (others at their prior)",
                               "log L", {p}, 1200, 300, "%.2f s"));
  }
  if (!panels.empty()) WritePanels(panels, path);
}

}  // namespace camsonar
