#include "apps/track_command.h"

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <optional>

#include "eval/front_end_metrics.h"
#include "eval/paper_table1.h"
#include "eval/streaming_track.h"
#include "eval/track_report.h"
#include "io/calibration_file.h"
#include "io/input_error.h"
#include "io/run.h"

namespace camsonar {
namespace {

// The one measurement log, what it was made from, and the truth to judge it by.
struct TrackInput {
  RunConfig config;
  std::vector<Measurement> log;
  std::vector<TruthSample> truth;
  std::string front_end = "measurement log";
  bool ran_front_ends = false;
  FrontEndStats stats;
};

// --run_yaml, or the run.yaml beside --measurements.
std::string RunYamlOf(const TrackOptions& o) {
  return o.run_yaml.empty()
             ? (std::filesystem::path(o.measurements).parent_path() / "run.yaml").string()
             : o.run_yaml;
}

TrackInput LoadMeasurementLog(const TrackOptions& o) {
  if (o.measurements.empty())
    throw std::invalid_argument("give --run, or --measurements (with --truth)");
  TrackInput in;
  in.config = ReadRunConfig(RunYamlOf(o));
  in.log = ReadMeasurementLog(o.measurements);
  if (!o.truth.empty()) in.truth = ReadTruthCsv(o.truth);
  return in;
}

// A run: its measurement log, or the front ends run on its frames and readings, steered by the
// paper's EKF with the estimators' options unless the steering section says otherwise.
TrackInput LoadRunAndFrontEnds(const TrackOptions& o, const SensorSuite& sensors, const Run& run) {
  TrackInput in;
  in.config = run.config;
  in.truth = run.truth;
  if (run.has_measurements) {
    in.log = run.measurements;
    return in;
  }
  const FrontEndOptions& fo = o.pipeline.front_end;
  in.log = RunSteeredFrontEnds(run, o.sonar_model, o.pipeline, fo, sensors, &in.stats);
  in.ran_front_ends = true;
  in.front_end = std::string(fo.camera ? "vision tracker" : "") +
                 (fo.camera && fo.sonar ? " + " : "") + (fo.sonar ? "sonar GPR localiser" : "");
  return in;
}

void AddFrontEndJson(JsonWriter* json, const TrackInput& in, const FrontEndOptions& fo) {
  const FrontEndStats& st = in.stats;
  if (fo.sonar) {
    json->Begin("sonar_front_end")
        .Number("readings", st.sonar.readings)
        .Number("fixes", st.sonar.fixes)
        .Number("dropped_outliers", st.sonar.dropped_outliers)
        .Number("too_few_echoes", st.sonar.too_few_echoes)
        .Number("unverified", st.sonar.unverified)
        .End();
  }
  if (!fo.camera) return;
  const FrontEndTruthErrors e = ScoreFrontEnd(st.per_frame, in.truth);
  json->Begin("vision_front_end")
      .Number("frames", st.frames)
      .Number("camera_measurements", st.camera_measurements)
      .Number("lost_frames", st.lost_frames)
      .Number("redetections", st.redetections)
      .Number("prior_resets", st.prior_resets)
      .Number("implausible_boxes", st.implausible)
      .String("sigma_3d", ScaleSigmaName(fo.sigma_3d))
      .Number("scale_abs_rel_error", e.scale_error)
      .Number("centre_error_px", e.centre_error_px)
      .Number("scored_frames", e.scored_frames)
      .Number("fps", st.tracker_seconds > 0 ? st.frames / st.tracker_seconds : 0)
      .End();
}

// The run's sensors, with those the front-end options switch off disabled.
SensorSuite SensorsFor(const RunConfig& c, const FrontEndOptions& fo) {
  SensorSuite s = SensorSuite::FromModels(c.camera, c.sonar);
  s.Enable(fo.camera, fo.sonar);
  return s;
}

// What metrics.json says of the input and the options, the same on both paths.
void AddRunJson(JsonWriter* json, const std::string& front_end, const EstimatorRunOptions& ro,
                long measurements, long truth_samples, const PipelineOptions& po) {
  const EstimatorOptions& eo = ro.estimator;
  json->String("front_end", front_end)
      .String("motion", MotionName(eo.motion.model))
      .Number("q", eo.motion.q)
      .Number("vertical_q_ratio", eo.motion.vertical_q_ratio)
      // The height bounds in use (robot frame z; null: none, docs/estimators.md).
      .Number("height_min_z", eo.height_bounds.min_z)
      .Number("height_max_z", eo.height_bounds.max_z);
  json->Number("lag_s", ro.lag_s)
      .Number("gate_probability", eo.gate_probability)
      .Number("history_s", eo.history_s)
      .Number("measurements", measurements)
      .Number("truth_samples", truth_samples);
  const FrontEndOptions& fo = po.front_end;
  json->String("sensors", std::string(fo.camera ? "camera" : "") +
                              (fo.camera && fo.sonar ? "," : "") + (fo.sonar ? "sonar" : ""));
  json->String("loss", RobustLossName(ro.batch_solve.loss));
}

// A run directory that holds only a measurement log (no frames, no sonar readings to localise):
// the log, its truth if any, and the run.yaml beside them.
bool IsMeasurementLogRun(const std::string& dir) {
  namespace fs = std::filesystem;
  return fs::exists(dir + "/measurements.csv") && !fs::exists(dir + "/frames.csv") &&
         !fs::exists(dir + "/sonar.csv");
}

// The long-log path: ekf and fixed_lag only, everything streamed (eval/streaming_track.h).
TrackResult TrackStreaming(const TrackOptions& o, const std::string& measurements,
                           const std::string& truth, const std::string& run_yaml) {
  const PipelineOptions& po = o.pipeline;
  const RunConfig config = ReadRunConfig(run_yaml);
  const SensorSuite sensors = SensorsFor(config, po.front_end);
  EstimatorRunOptions ro = po.estimators;
  ro.estimator = ForRun(ro.estimator, config);

  OutputDir out(o.out_dir);
  StreamingTrackOptions so;
  so.measurements = measurements;
  so.truth = truth;
  so.out_dir = out.path();
  so.estimators = ro;
  so.plots = o.plots;
  const auto start = std::chrono::steady_clock::now();
  auto last_report = start;
  so.progress = [&](double fraction, double log_t) {
    const auto now = std::chrono::steady_clock::now();
    if (fraction < 1 && now - last_report < std::chrono::seconds(5)) return;
    last_report = now;
    const double elapsed = std::chrono::duration<double>(now - start).count();
    std::fprintf(
        stderr, "  track: %3.0f%% of the log (t = %.0f s), %.0f s elapsed%s\n", 100 * fraction,
        log_t, elapsed,
        fraction > 0.02 && fraction < 1
            ? (", about " + std::to_string(static_cast<long>(elapsed * (1 - fraction) / fraction)) +
               " s left")
                  .c_str()
            : "");
  };
  const StreamingTrackResult r = StreamTrack(so, sensors);
  if (r.measurements == 0) throw InputError(measurements, 0, "no measurements to track");

  JsonWriter json;
  json.Begin();
  AddRunJson(&json, "measurement log", ro, r.measurements, r.truth_samples, po);
  json.String("memory", "streamed");
  AddPipelineOptionsJson(&json, po);
  if (ro.which.count(EstimatorKind::kFixedLag)) {
    auto steps = [&](const char* key, const StepTimes& st) {
      json.Begin(key)
          .Number("steps", st.steps)
          .Number("median_ms", st.median_ms)
          .Number("p99_ms", st.p99_ms)
          .End();
    };
    json.Begin("fixed_lag_steps");
    steps("first_10min", r.fixed_lag_first_10min);
    steps("last_10min", r.fixed_lag_last_10min);
    json.Number("max_window", r.fixed_lag_max_window).End();
  }
  json.Begin("estimators");
  std::string table = EstimatorTableHeader();
  for (size_t i = 0; i < r.estimators.size(); ++i) {
    AddEstimatorMetrics(&json, r.estimators[i], r.stats[i]);
    table += EstimatorTableRow(r.estimators[i], r.stats[i]);
  }
  json.End().End();
  std::ofstream(out.File("metrics.json")) << json.str() << "\n";
  WriteErrorsCsv(r.estimators, r.stats, out.File("errors.csv"));
  table += FormatPaperTable1();
  out.Commit();
  return {table};
}

// The log to fuse and the sensors to fuse it with, the calibration applied (extrinsics before
// the front ends, which project the prior; offset and scales to the log they make).
void LoadInput(const TrackOptions& o, const CalibrationFile* calibration, TrackInput* in,
               std::optional<SensorSuite>* suite) {
  const PipelineOptions& po = o.pipeline;
  if (!o.run_dir.empty()) {
    Run run = LoadRun(o.run_dir);
    if (calibration) ApplyCalibration(*calibration, &run.config, nullptr);
    suite->emplace(SensorsFor(run.config, po.front_end));
    *in = LoadRunAndFrontEnds(o, **suite, run);
    if (calibration) ApplyCalibration(*calibration, &in->config, &in->log);
  } else {
    *in = LoadMeasurementLog(o);
    if (calibration) ApplyCalibration(*calibration, &in->config, &in->log);
    suite->emplace(SensorsFor(in->config, po.front_end));
  }
}

}  // namespace

RunMeasurements LoadRunMeasurements(const TrackOptions& o) {
  std::optional<CalibrationFile> calibration;
  if (!o.calibration.empty()) calibration = ReadCalibrationFile(o.calibration);
  TrackInput in;
  std::optional<SensorSuite> suite;
  LoadInput(o, calibration ? &*calibration : nullptr, &in, &suite);
  return {in.config, in.log, in.truth, in.ran_front_ends && o.pipeline.front_end.camera};
}

TrackResult Track(const TrackOptions& o) {
  const PipelineOptions& po = o.pipeline;
  std::fprintf(stderr, "  effective options (usable as --config):\n%s",
               PipelineOptionsYaml(po).c_str());
  std::optional<CalibrationFile> calibration;
  if (!o.calibration.empty()) calibration = ReadCalibrationFile(o.calibration);
  // A calibration's time offset reorders the log, so a calibrated track is held in memory.
  if (o.stream && CanStream(po.estimators) && !calibration) {
    if (o.run_dir.empty() && !o.measurements.empty()) {
      return TrackStreaming(o, o.measurements, o.truth, RunYamlOf(o));
    }
    if (!o.run_dir.empty() && IsMeasurementLogRun(o.run_dir)) {
      const std::string truth = o.run_dir + "/truth.csv";
      return TrackStreaming(o, o.run_dir + "/measurements.csv",
                            std::filesystem::exists(truth) ? truth : "", o.run_dir + "/run.yaml");
    }
  }
  TrackInput in;
  std::optional<SensorSuite> suite;
  LoadInput(o, calibration ? &*calibration : nullptr, &in, &suite);
  const SensorSuite& sensors = *suite;
  if (in.log.empty())
    throw InputError(o.run_dir.empty() ? o.measurements : o.run_dir, 0, "no measurements to track");

  EstimatorRunOptions ro = po.estimators;
  ro.estimator = ForRun(ro.estimator, in.config);
  if (calibration && calibration->q > 0) ro.estimator.motion.q = calibration->q;
  const std::vector<EstimatorRun> runs = RunEstimators(in.log, sensors, ro);
  const TruthTrack truth(in.truth);
  std::unique_ptr<CramerRaoBounds> bounds;
  if (!truth.empty())
    bounds = std::make_unique<CramerRaoBounds>(
        BoundsAlongTruth(in.log, truth, sensors, ro.estimator, in.config.initial_position));

  OutputDir out(o.out_dir);
  WriteMeasurementLog(in.log, out.File("measurements.csv"));
  if (!in.stats.per_frame.empty()) WriteTrackerFrames(in.stats.per_frame, out.File("tracker.csv"));
  JsonWriter json;
  json.Begin();
  AddRunJson(&json, in.front_end, ro, static_cast<long>(in.log.size()),
             static_cast<long>(in.truth.size()), po);
  json.String("memory", "in memory");
  if (!o.calibration.empty()) json.String("calibration", o.calibration);
  const FrontEndOptions& fo = po.front_end;
  if (in.ran_front_ends) AddFrontEndJson(&json, in, fo);
  AddPipelineOptionsJson(&json, po);
  json.Begin("estimators");
  std::string table = EstimatorTableHeader();
  std::vector<EstimatorSummary> summaries;
  std::vector<AxisStats> stats;
  for (const EstimatorRun& r : runs) {
    WriteTrajectory(r, out.path());
    summaries.push_back(Summarise(r));
    stats.push_back(EvaluateTrajectory(r, truth, bounds.get()));
    AddEstimatorMetrics(&json, summaries.back(), stats.back());
    table += EstimatorTableRow(summaries.back(), stats.back());
  }
  json.End().End();
  std::ofstream(out.File("metrics.json")) << json.str() << "\n";
  WriteErrorsCsv(summaries, stats, out.File("errors.csv"));
  table += FormatPaperTable1();
  if (o.plots && !truth.empty()) WriteTrackPlots(runs, in.truth, out.path());
  out.Commit();
  return {table};
}

}  // namespace camsonar
