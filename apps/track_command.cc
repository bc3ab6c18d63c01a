#include "apps/track_command.h"

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <optional>

#include "eval/front_end_metrics.h"
#include "eval/paper_table1.h"
#include "eval/track_report.h"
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

TrackInput LoadMeasurementLog(const TrackOptions& o) {
  if (o.measurements.empty())
    throw std::invalid_argument("give --run, or --measurements (with --truth)");
  TrackInput in;
  const std::string cfg =
      o.run_yaml.empty()
          ? (std::filesystem::path(o.measurements).parent_path() / "run.yaml").string()
          : o.run_yaml;
  in.config = ReadRunConfig(cfg);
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

}  // namespace

TrackResult Track(const TrackOptions& o) {
  const PipelineOptions& po = o.pipeline;
  std::fprintf(stderr, "  effective options (usable as --config):\n%s",
               PipelineOptionsYaml(po).c_str());
  auto make_sensors = [&](const RunConfig& c) {
    SensorSuite s = SensorSuite::FromModels(c.camera, c.sonar);
    s.Enable(po.front_end.camera, po.front_end.sonar);
    return s;
  };
  TrackInput in;
  std::optional<SensorSuite> suite;
  if (!o.run_dir.empty()) {
    const Run run = LoadRun(o.run_dir);
    suite.emplace(make_sensors(run.config));
    in = LoadRunAndFrontEnds(o, *suite, run);
  } else {
    in = LoadMeasurementLog(o);
    suite.emplace(make_sensors(in.config));
  }
  const SensorSuite& sensors = *suite;
  if (in.log.empty())
    throw InputError(o.run_dir.empty() ? o.measurements : o.run_dir, 0, "no measurements to track");

  EstimatorRunOptions ro = po.estimators;
  ro.estimator.initial_position = in.config.initial_position;
  const std::vector<EstimatorRun> runs = RunEstimators(in.log, sensors, ro);
  const TruthTrack truth(in.truth);
  std::unique_ptr<CramerRaoBounds> bounds;
  if (!truth.empty())
    bounds = std::make_unique<CramerRaoBounds>(
        BoundsAlongTruth(in.log, truth, sensors, ro.estimator, in.config.initial_position));

  OutputDir out(o.out_dir);
  WriteMeasurementLog(in.log, out.File("measurements.csv"));
  if (!in.stats.per_frame.empty()) WriteTrackerFrames(in.stats.per_frame, out.File("tracker.csv"));
  const EstimatorOptions& eo = ro.estimator;
  JsonWriter json;
  json.Begin()
      .String("front_end", in.front_end)
      .String("motion", MotionName(eo.motion.model))
      .Number("q", eo.motion.q);
  json.Number("lag_s", ro.lag_s)
      .Number("gate_probability", eo.gate_probability)
      .Number("history_s", eo.history_s)
      .Number("measurements", in.log.size())
      .Number("truth_samples", in.truth.size());
  const FrontEndOptions& fo = po.front_end;
  json.String("sensors", std::string(fo.camera ? "camera" : "") +
                             (fo.camera && fo.sonar ? "," : "") + (fo.sonar ? "sonar" : ""));
  json.String("loss", RobustLossName(ro.batch_solve.loss));
  if (in.ran_front_ends) AddFrontEndJson(&json, in, fo);
  AddPipelineOptionsJson(&json, po);
  json.Begin("estimators");
  std::string table = EstimatorTableHeader();
  for (const EstimatorRun& r : runs) {
    WriteTrajectory(r, out.path());
    const AxisStats s = EvaluateTrajectory(r, truth, bounds.get());
    AddEstimatorMetrics(&json, r, s);
    table += EstimatorTableRow(r, s);
  }
  json.End().End();
  std::ofstream(out.File("metrics.json")) << json.str() << "\n";
  table += FormatPaperTable1();
  if (o.plots && !truth.empty()) WriteTrackPlots(runs, in.truth, out.path());
  out.Commit();
  return {table};
}

}  // namespace camsonar
