#include "eval/pipeline_options.h"

#include "io/yaml_file.h"

namespace camsonar {
namespace {

// One list of fields per section, for reading (YamlFields) and recording (OptionsRecorder).
template <typename V, typename O>
void FrontEndFields(O* o, V* f) {
  f->Bool("camera", &o->camera);
  f->Bool("sonar", &o->sonar);
  f->Choice("sigma_3d", ScaleSigmaNames(), &o->sigma_3d);
  f->Bool("posture_scale", &o->posture_scale);
  f->Bool("feet_on_floor", &o->feet_on_floor);
  f->Number("standing_registration_s", 0, FrontEndOptions::kMaxStandingRegistrationS,
            &o->standing_registration_s);
}
template <typename V, typename O>
void LocaliserFields(O* o, V* f) {
  f->Number("coarse_step_m", 0.01, 2, &o->coarse_step_m);
  f->Integer("max_iterations", 1, 1000, &o->max_iterations);
  f->Number("outlier_quantile", 0.5, 0.999999, &o->outlier_quantile);
  f->Number("late_sigma", 0, 100, &o->late_sigma);
  f->Bool("accept_unverified_pairs", &o->accept_unverified_pairs);
}
template <typename V, typename O>
void EstimatorFields(O* o, V* f) {
  f->Choice("motion", MotionModelNames(), &o->motion.model);
  f->Number("q", 1e-9, 1e3, &o->motion.q);
  f->Number("vertical_q_ratio", kMinVerticalQRatio, kMaxVerticalQRatio,
            &o->motion.vertical_q_ratio);
  f->Number("initial_sigma_m", 1e-6, 1e3, &o->initial_sigma_m);
  f->Number("initial_velocity_sigma_mps", 1e-6, 1e3, &o->initial_velocity_sigma_mps);
  f->Number("gate_probability", 0, 0.999999999, &o->gate_probability);
  f->Number("history_s", 0, 1e6, &o->history_s);
  f->Bool("bound_height", &o->bound_height);
}
template <typename V, typename O>
void SolveFields(O* o, V* f) {
  f->Choice("loss", RobustLossNames(), &o->loss);
  f->Number("loss_scale", 1e-6, 1e6, &o->loss_scale);
}

template <typename O>
std::vector<OptionsRecorder::Entry> Record(const char* section, O o,
                                           void (*fields)(O*, OptionsRecorder*)) {
  OptionsRecorder r(section);
  fields(&o, &r);
  return r.entries();
}

std::vector<OptionsRecorder::Entry> Entries(const PipelineOptions& o) {
  std::vector<OptionsRecorder::Entry> all;
  auto add = [&](const std::vector<OptionsRecorder::Entry>& e) {
    all.insert(all.end(), e.begin(), e.end());
  };
  add(Record("front_end", o.front_end, FrontEndFields<OptionsRecorder, FrontEndOptions>));
  {
    OptionsRecorder r("tracker");
    TrackerOptions t = o.front_end.tracker;
    TrackerOptions::VisitFields(&t, &r);
    add(r.entries());
  }
  add(Record("sonar_localiser", o.front_end.localiser,
             LocaliserFields<OptionsRecorder, SonarLocaliserOptions>));
  add(Record("estimator", o.estimators.estimator,
             EstimatorFields<OptionsRecorder, EstimatorOptions>));
  {
    OptionsRecorder r("ekf");
    r.Number("reset_after_s", 0, 0, &o.estimators.ekf_reset_after_s);
    add(r.entries());
  }
  {
    OptionsRecorder r("fixed_lag");
    r.Number("lag_s", 0, 0, &o.estimators.lag_s);
    r.Number("reset_after_s", 0, 0, &o.estimators.fixed_lag_reset_after_s);
    r.Choice("solver", TrajectorySolverNames(), &o.estimators.fixed_lag_solve.solver);
    add(r.entries());
  }
  add(Record("solve", o.estimators.batch_solve,
             SolveFields<OptionsRecorder, TrajectorySolveOptions>));
  const EkfSteeringOptions s = o.EffectiveSteering();
  {
    OptionsRecorder r("steering");
    r.Choice("motion", MotionModelNames(), &s.ekf.motion.model);
    r.Number("q", 0, 0, &s.ekf.motion.q);
    r.Number("vertical_q_ratio", 0, 0, &s.ekf.motion.vertical_q_ratio);
    r.Number("gate_probability", 0, 0, &s.ekf.gate_probability);
    r.Number("reset_after_s", 0, 0, &s.reset_after_s);
    add(r.entries());
  }
  return all;
}

}  // namespace

EkfSteeringOptions PipelineOptions::EffectiveSteering() const {
  EkfSteeringOptions s;
  s.ekf = estimators.estimator;
  if (steering.motion) {
    s.ekf.motion.model = *steering.motion;
    if (!steering.q) s.ekf.motion.q = DefaultProcessNoise(*steering.motion);
  }
  if (steering.q) s.ekf.motion.q = *steering.q;
  s.ekf.motion.vertical_q_ratio = steering.vertical_q_ratio;
  if (steering.gate_probability) s.ekf.gate_probability = *steering.gate_probability;
  s.reset_after_s = steering.reset_after_s;
  return s;
}

std::vector<Measurement> RunSteeredFrontEnds(const Run& run, const std::string& sonar_model,
                                             const PipelineOptions& options,
                                             const FrontEndOptions& front_end,
                                             const SensorSuite& sensors, FrontEndStats* stats) {
  EkfSteeringOptions so = options.EffectiveSteering();
  so.ekf = ForRun(so.ekf, run.config);
  EkfSteeringFilter steering(sensors, so);
  return RunFrontEnds(run, sonar_model, front_end, &steering, stats);
}

PipelineOptions LoadPipelineOptions(const std::string& path) {
  PipelineOptions o;
  const cv::FileStorage fs = OpenYaml(path, "options file");
  YamlFields top(fs.root(), path, "");
  {
    YamlFields f(top.Child("front_end"), path, "front_end");
    FrontEndFields(&o.front_end, &f);
    f.RejectUnknown();
  }
  o.front_end.tracker = TrackerOptions::FromYaml(top.Child("tracker"), path, "tracker");
  {
    YamlFields f(top.Child("sonar_localiser"), path, "sonar_localiser");
    LocaliserFields(&o.front_end.localiser, &f);
    f.RejectUnknown();
  }
  {
    YamlFields f(top.Child("estimator"), path, "estimator");
    EstimatorOptions& e = o.estimators.estimator;
    EstimatorFields(&e, &f);
    if (f.Has("motion") && !f.Has("q")) e.motion.q = DefaultProcessNoise(e.motion.model);
    f.RejectUnknown();
  }
  {
    YamlFields f(top.Child("ekf"), path, "ekf");
    f.Number("reset_after_s", 0, 1e6, &o.estimators.ekf_reset_after_s);
    f.RejectUnknown();
  }
  {
    YamlFields f(top.Child("fixed_lag"), path, "fixed_lag");
    f.Number("lag_s", 1e-3, 1e6, &o.estimators.lag_s);
    f.Number("reset_after_s", 0, 1e6, &o.estimators.fixed_lag_reset_after_s);
    f.Choice("solver", TrajectorySolverNames(), &o.estimators.fixed_lag_solve.solver);
    f.RejectUnknown();
  }
  {
    YamlFields f(top.Child("solve"), path, "solve");
    SolveFields(&o.estimators.batch_solve, &f);
    o.estimators.fixed_lag_solve.loss = o.estimators.batch_solve.loss;
    o.estimators.fixed_lag_solve.loss_scale = o.estimators.batch_solve.loss_scale;
    f.RejectUnknown();
  }
  {
    YamlFields f(top.Child("steering"), path, "steering");
    EstimatorOptions e = o.estimators.estimator;
    EstimatorFields(&e, &f);  // only motion, q, vertical_q_ratio and gate_probability are taken
    if (f.Has("motion")) o.steering.motion = e.motion.model;
    if (f.Has("q")) o.steering.q = e.motion.q;
    if (f.Has("vertical_q_ratio")) o.steering.vertical_q_ratio = e.motion.vertical_q_ratio;
    if (f.Has("gate_probability")) o.steering.gate_probability = e.gate_probability;
    for (const char* k :
         {"initial_sigma_m", "initial_velocity_sigma_mps", "history_s", "bound_height"})
      if (f.Has(k))
        throw InputError(path, 0,
                         std::string("field 'steering.") + k + "': follows the estimator section");
    f.Number("reset_after_s", 0, 1e6, &o.steering.reset_after_s);
    f.RejectUnknown();
  }
  top.RejectUnknown();
  return o;
}

std::string PipelineOptionsYaml(const PipelineOptions& o) {
  std::string out = "%YAML:1.0\n";
  std::string section;
  for (const OptionsRecorder::Entry& e : Entries(o)) {
    if (e.section != section) out += (section = e.section) + ":\n";
    out += "  " + e.key + ": " + (e.quoted ? "\"" + e.value + "\"" : e.value) + "\n";
  }
  return out;
}

void AddPipelineOptionsJson(JsonWriter* json, const PipelineOptions& o) {
  json->Begin("options");
  std::string section;
  for (const OptionsRecorder::Entry& e : Entries(o)) {
    if (e.section != section) {
      if (!section.empty()) json->End();
      json->Begin(section = e.section);
    }
    if (e.quoted) {
      json->String(e.key, e.value);
    } else {
      json->Number(e.key, std::stod(e.value));
    }
  }
  if (!section.empty()) json->End();
  json->End();
}

}  // namespace camsonar
