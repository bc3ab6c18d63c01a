#include "apps/calibrate_command.h"

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <optional>
#include <set>
#include <sstream>
#include <stdexcept>

#include "estimator/calibration.h"
#include "eval/calibration_report.h"
#include "io/calibration_file.h"
#include "io/input_error.h"
#include "io/input_file.h"
#include "io/run.h"

namespace camsonar {
namespace fs = std::filesystem;

std::string RunCalibrate(const CalibrateCommandOptions& o) {
  if (o.out_dir.empty()) throw std::invalid_argument("--out is required");
  if (o.input.run_dir.empty() == o.input.measurements.empty())
    throw std::invalid_argument("give exactly one of --run and --measurements");
  if (o.truth != "use" && o.truth != "ignore")
    throw std::invalid_argument("--truth must be use or ignore, not " + Excerpt(o.truth));
  if (o.anchor != "auto" && o.anchor != "initial_box" && o.anchor != "none")
    throw std::invalid_argument("--anchor must be auto, initial_box or none, not " +
                                Excerpt(o.anchor));
  CalibrationOptions co;
  co.extrinsics = co.time_offset = co.q = co.camera_scale = co.sonar_scale = false;
  {
    std::stringstream in(o.params);
    std::string p;
    std::set<std::string> seen;
    while (std::getline(in, p, ',')) {
      if (p == "extrinsics") {
        co.extrinsics = true;
      } else if (p == "time_offset") {
        co.time_offset = true;
      } else if (p == "noise") {
        co.q = co.camera_scale = co.sonar_scale = true;
      } else if (p == "q") {
        co.q = true;
      } else if (p == "camera_scale") {
        co.camera_scale = true;
      } else if (p == "sonar_scale") {
        co.sonar_scale = true;
      } else if (p == "sonar_origin") {
        co.sonar_origin = true;
      } else {
        throw std::invalid_argument("--params: " + Excerpt(p) +
                                    " is not a parameter (extrinsics, time_offset, noise = q, "
                                    "camera_scale, sonar_scale; sonar_origin)");
      }
      if (!seen.insert(p).second) throw std::invalid_argument("--params: " + p + " twice");
    }
    if (seen.empty()) throw std::invalid_argument("--params is empty");
  }
  co.use_truth = o.truth == "use";
  co.estimator = o.input.pipeline.estimators.estimator;
  co.progress = [](const std::string& s) { std::fprintf(stderr, "  calibrate: %s\n", s.c_str()); };
  const std::string dir = o.input.run_dir.empty()
                              ? fs::path(o.input.measurements).parent_path().string()
                              : o.input.run_dir;
  // Refuse a bad output before the front ends run.
  OutputDir out(o.out_dir,
                {o.input.run_dir, o.input.measurements, o.input.run_yaml, o.input.calibration});
  const auto start = std::chrono::steady_clock::now();
  RunMeasurements rm = LoadRunMeasurements(o.input);
  if (rm.truth.empty() && fs::exists(dir + "/truth.csv") && o.input.run_dir.empty())
    rm.truth = ReadTruthCsv(dir + "/truth.csv");
  if (co.use_truth && rm.truth.empty())
    throw InputError(dir, 0, "--truth=use: the run has no truth.csv");
  co.estimator.initial_position = rm.config.initial_position;
  co.anchor_initial_box =
      o.anchor == "initial_box" || (o.anchor == "auto" && rm.camera_from_tracker);
  if (co.anchor_initial_box && co.extrinsics)
    co.progress(
        "the initial box's anchor: the translation across the optical axis follows from "
        "the rest (docs/calibration.md)");
  std::optional<CalibrationFile> start_file;
  if (!o.input.calibration.empty()) start_file = ReadCalibrationFile(o.input.calibration);
  // A simulated run's true values (camsonar simulate --perturb_...), for errors and bounds.
  std::optional<CalibrationFile> truth_file;
  std::optional<CalibrationVector> true_values;
  if (fs::exists(dir + "/calibration_truth.yaml")) {
    truth_file = ReadCalibrationFile(dir + "/calibration_truth.yaml");
    CalibrationFile t = *truth_file;
    // Relative to what the log now says: a starting calibration already moved its clock.
    if (start_file && start_file->has_time_offset) t.time_offset_s -= start_file->time_offset_s;
    true_values = CalibrationVectorOf(rm.config, t.R_cam_robot, t.t_cam_robot, t.time_offset_s,
                                      t.q > 0 ? t.q : co.estimator.motion.q, t.camera_scale,
                                      t.sonar_scale, t.has_receivers ? &t.receivers : nullptr);
  }
  const CalibrationResult r =
      Calibrate(rm.log, rm.config, rm.truth, co, true_values ? &*true_values : nullptr);
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  CalibrationFile result = CalibrationFileOf(r);
  if (start_file) {  // the estimate is on top of the starting calibration
    if (!result.has_extrinsics && start_file->has_extrinsics) {
      result.has_extrinsics = true;
      result.R_cam_robot = start_file->R_cam_robot;
      result.t_cam_robot = start_file->t_cam_robot;
    }
    if (start_file->has_time_offset) {
      result.time_offset_s += start_file->time_offset_s;
      result.has_time_offset = true;
    }
    if (start_file->has_scales) {
      result.camera_scale *= start_file->camera_scale;
      result.sonar_scale *= start_file->sonar_scale;
      result.has_scales = true;
    }
    if (result.q == 0) result.q = start_file->q;
    if (!result.has_receivers && start_file->has_receivers) {
      result.has_receivers = true;
      result.receivers = start_file->receivers;
    }
  }
  WriteCalibrationFile(result, out.File("calibration.yaml"));
  // The errors against the truth of the final, absolute calibration.
  CalibrationResult absolute = r;
  absolute.time_offset_s = result.time_offset_s;
  absolute.camera_scale = result.camera_scale;
  absolute.sonar_scale = result.sonar_scale;
  WriteCalibrationMetrics(absolute, true_values ? &*true_values : nullptr,
                          truth_file ? &*truth_file : nullptr, seconds, out.File("metrics.json"));
  WriteCalibrationPlot(r, out.File("report.png"));
  out.Commit();
  std::string table = FormatCalibration(r, true_values ? &*true_values : nullptr);
  char buf[200];
  std::snprintf(buf, sizeof buf, "%d measurements, %d rounds, %d likelihood evaluations, %.2f s\n",
                static_cast<int>(rm.log.size()), r.rounds, r.likelihood_evaluations, seconds);
  return table + buf;
}

}  // namespace camsonar
