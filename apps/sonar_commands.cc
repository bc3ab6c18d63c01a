#include "apps/sonar_commands.h"

#include <Eigen/LU>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <memory>

#include "eval/estimator_metrics.h"
#include "eval/truth.h"
#include "io/input_error.h"
#include "io/json_writer.h"
#include "io/run.h"
#include "io/sweep.h"
#include "sonar/sonar_gpr_model.h"
#include "sonar/sonar_localiser.h"

namespace camsonar {
namespace {

struct Evaluated {
  std::string name;
  PlanarErrors errors;
  SonarLocaliserStats stats;
  double per_second = 0;
  std::vector<Measurement> log;
};

Evaluated Evaluate(const std::string& name, const SonarLocaliser& loc, const camsonar::Run& run) {
  Evaluated e;
  e.name = name;
  const Eigen::Vector3d origin = run.config.sonar.Origin();
  std::vector<double> times;
  for (const SonarReading& r : run.sonar) times.push_back(r.t);
  const std::vector<const TruthSample*> truth = TruthAtTimes(run.truth, times);
  for (size_t k = 0; k < run.sonar.size(); ++k) {
    const auto fix = loc.Localise(run.sonar[k], &e.stats);
    if (!fix) continue;
    e.log.push_back(ToMeasurement(*fix));
    if (!truth[k]) continue;
    const Eigen::Vector2d z = SonarMeasurementModel<double>(truth[k]->position - origin);
    e.errors.Add(fix->z - z, fix->covariance);
  }
  // Throughput: localise every reading repeatedly for at least 0.3 s.
  const auto t0 = std::chrono::steady_clock::now();
  long count = 0;
  double elapsed = 0;
  while (elapsed < 0.3 && !run.sonar.empty()) {
    for (const SonarReading& r : run.sonar) loc.Localise(r);
    count += run.sonar.size();
    elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  }
  e.per_second = elapsed > 0 ? count / elapsed : 0;
  return e;
}

}  // namespace

void TrainSonar(const std::string& sweep_dir, const std::string& out_file) {
  const RunConfig config = ReadRunConfig(sweep_dir + "/run.yaml");
  const std::vector<SweepSample> sweep = ReadSweepCsv(sweep_dir + "/sweep.csv");
  SonarTrainingOptions options;
  options.progress = [](const std::string& what) {
    std::fprintf(stderr, "  train-sonar: %s\n", what.c_str());
  };
  const auto t0 = std::chrono::steady_clock::now();
  const SonarGprModel model = SonarGprModel::Train(sweep, config.sonar, options);
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  model.Save(out_file, "trained by camsonar train-sonar from " + sweep_dir + " (" +
                           std::to_string(sweep.size()) + " readings); " + config.description);
  std::printf("trained 4 receiver models from %zu sweep readings in %.1f s -> %s\n", sweep.size(),
              seconds, out_file.c_str());
  std::printf("  %-9s %8s %8s %10s %10s %7s %9s\n", "receiver", "l_x [m]", "l_y [m]", "sf [m]",
              "sn [m]", "points", "outliers");
  for (int i = 0; i < kNumReceivers; ++i) {
    const GpHyperparameters& h = model.gp(i).hyperparameters();
    std::printf("  %-9d %8.3f %8.3f %10.4f %10.4f %7d %9d\n", i + 1, h.length_x, h.length_y,
                std::sqrt(h.signal_var), std::sqrt(h.noise_var), model.gp(i).size(),
                model.outliers_removed()[i]);
  }
  std::printf(
      "  straight-line model residual sigma: %.4f m (the trilateration baseline's range noise)\n",
      model.geometric_sigma_m());
}

SonarEvalSummary EvalSonar(const std::string& run_dir, const std::string& model_file,
                           const std::string& out_dir) {
  const camsonar::Run run = LoadRun(run_dir, /*check_frames=*/false);
  if (run.sonar.empty())
    throw InputError(run_dir + "/sonar.csv", 0, "no sonar readings to localise");
  if (!run.has_truth) throw InputError(run_dir, 0, "eval-sonar needs truth.csv");
  const SonarGprModel model = SonarGprModel::Load(model_file);
  model.CheckGeometry(run.config.sonar, run_dir + "/run.yaml");
  const double c = run.config.sonar.speed_of_sound_mps;
  const SonarLocaliser gpr(model, c);
  const GeometricRangeModel straight(model.receiver_offsets(), model.geometric_sigma_m(),
                                     model.region());
  const SonarLocaliser trilateration(straight, c);
  const std::vector<Evaluated> results = {Evaluate("gpr", gpr, run),
                                          Evaluate("trilateration", trilateration, run)};

  OutputDir out(out_dir);
  JsonWriter json;
  json.Begin()
      .String("run", run_dir)
      .String("sonar_model", model_file)
      .Number("readings", run.sonar.size());
  std::string table;
  char buf[256];
  std::snprintf(buf, sizeof buf, "%-14s %6s %9s %9s %9s %9s %7s %7s %7s %7s %10s\n", "localiser",
                "fixes", "mae_x [m]", "mae_y [m]", "rmse_x", "rmse_y", "nees", "drops", "few",
                "unver", "loc/s");
  table += buf;
  for (const Evaluated& e : results) {
    const Eigen::Vector2d mae = e.errors.Mae();
    const Eigen::Vector2d rmse = e.errors.Rmse();
    json.Begin(e.name)
        .Number("fixes", e.stats.fixes)
        .Number("evaluated", e.errors.n)
        .Begin("mean_abs_error_m")
        .Number("x_u", mae.x())
        .Number("y_u", mae.y())
        .End()
        .Begin("rmse_m")
        .Number("x_u", rmse.x())
        .Number("y_u", rmse.y())
        .End()
        .Number("nees_mean", e.errors.MeanNees())
        .Number("dropped_outliers", e.stats.dropped_outliers)
        .Number("too_few_echoes", e.stats.too_few_echoes)
        .Number("rejected", e.stats.rejected)
        .Number("unverified", e.stats.unverified)
        .Number("outside_region", e.stats.outside_region)
        .Number("localisations_per_s", e.per_second)
        .End();
    std::snprintf(
        buf, sizeof buf, "%-14s %6ld %9.4f %9.4f %9.4f %9.4f %7.2f %7ld %7ld %7ld %10.0f\n",
        e.name.c_str(), e.stats.fixes, mae.x(), mae.y(), rmse.x(), rmse.y(), e.errors.MeanNees(),
        e.stats.dropped_outliers, e.stats.too_few_echoes, e.stats.unverified, e.per_second);
    table += buf;
    WriteMeasurementLog(e.log, out.File("measurements_" + e.name + ".csv"));
  }
  json.End();
  std::ofstream(out.File("metrics.json")) << json.str() << "\n";
  out.Commit();
  return {table};
}

}  // namespace camsonar
