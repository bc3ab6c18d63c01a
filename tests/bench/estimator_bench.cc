// Estimator speed on the benchmark problem (issue: random-walk truth, q = 0.25 m^2/s per axis,
// camera 640x480, f = 525 px, 25 Hz, sigma 3 px; sonar 5 Hz, sigma 0.05 m; one state per
// measurement time), simulated by `camsonar simulate --measurements_only
// --truth_motion=random_walk` with the indoor scene, whose measurement section is that problem.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <filesystem>
#include <map>

#include "estimator/batch_smoother.h"
#include "estimator/ekf.h"
#include "estimator/fixed_lag_smoother.h"
#include "estimator/rts.h"
#include "io/run.h"
#include "sim/simulate.h"

namespace camsonar {
namespace {

struct Problem {
  RunConfig config;
  std::vector<Measurement> log;
};

const Problem& Log(int minutes) {
  static std::map<int, Problem> cache;
  auto it = cache.find(minutes);
  if (it != cache.end()) return it->second;
  const Scene scene = LoadScene(std::string(CAMSONAR_DATA_DIR) + "/scenes/indoor.yaml");
  SimulateOptions o;
  o.mode = SimulationMode::kMeasurementsOnly;
  o.truth_motion = TruthMotion::kRandomWalk;
  o.duration_s = 60.0 * minutes;
  o.seed = 1;
  const std::string dir =
      (std::filesystem::temp_directory_path() / ("camsonar-bench-" + std::to_string(minutes)))
          .string();
  Simulate(scene, o, dir);
  const camsonar::Run run = LoadRun(dir);
  std::filesystem::remove_all(dir);
  return cache[minutes] = {run.config, run.measurements};
}

EstimatorOptions Options(const RunConfig& config) {
  EstimatorOptions o;
  o.initial_position = config.initial_position;
  return o;
}

// Arg 0: the step store grows as it goes; 1: reserved for the log, as `track` does.
void BM_EkfUpdates(benchmark::State& state) {
  const Problem& p = Log(10);
  const SensorSuite sensors = SensorSuite::FromModels(p.config.camera, p.config.sonar);
  state.SetLabel(state.range(0) ? "reserved" : "growing");
  for (auto _ : state) {
    Ekf ekf(sensors, Options(p.config));
    if (state.range(0)) ekf.Reserve(p.log.size());
    for (const Measurement& m : p.log) ekf.Add(m);
    benchmark::DoNotOptimize(ekf.steps().back().x);
  }
  state.SetItemsProcessed(state.iterations() * p.log.size());
}

// Arg 0: the chain solver (the default), 1: Ceres, its reference, in the same run.
void BM_FixedLagStep(benchmark::State& state) {
  const Problem& p = Log(10);
  const SensorSuite sensors = SensorSuite::FromModels(p.config.camera, p.config.sonar);
  TrajectorySolveOptions solve = FixedLagSmoother::FastSolveOptions();
  solve.solver = state.range(0) == 0 ? TrajectorySolver::kChain : TrajectorySolver::kCeres;
  state.SetLabel(TrajectorySolverName(solve.solver));
  std::vector<double> t;
  size_t max_window = 0;
  for (auto _ : state) {
    FixedLagSmoother fl(sensors, Options(p.config), 2.0, solve);
    fl.on_head = [](const StateEstimate&) {};  // streamed, not stored: memory stays bounded
    fl.on_lagged = [](const StateEstimate&) {};
    for (const Measurement& m : p.log) fl.Add(m);
    t = fl.step_seconds();
    max_window = fl.max_window_size();
  }
  std::sort(t.begin(), t.end());
  state.counters["median_ms"] = 1e3 * t[t.size() / 2];
  state.counters["p99_ms"] = 1e3 * t[t.size() * 99 / 100];
  state.counters["max_ms"] = 1e3 * t.back();
  state.counters["max_window_states"] = static_cast<double>(max_window);
  state.SetItemsProcessed(state.iterations() * p.log.size());
}

void BM_Batch(benchmark::State& state) {
  const Problem& p = Log(static_cast<int>(state.range(0)));
  const SensorSuite sensors = SensorSuite::FromModels(p.config.camera, p.config.sonar);
  const EstimatorOptions o = Options(p.config);
  Ekf ekf(sensors, o);
  for (const Measurement& m : p.log) ekf.Add(m);
  const std::vector<StateEstimate> rts = RtsSmooth(ekf.steps(), o.motion);
  int iterations = 0;
  for (auto _ : state) {
    const BatchResult b = BatchSmooth(ekf.steps(), rts, sensors, o);
    iterations = b.summary.iterations;
    benchmark::DoNotOptimize(b.estimates.back().x);
  }
  state.counters["states"] = static_cast<double>(ekf.steps().size());
  state.counters["ceres_iterations"] = iterations;
}

BENCHMARK(BM_EkfUpdates)->Arg(0)->Arg(1)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_FixedLagStep)->Arg(0)->Arg(1)->Iterations(1)->Unit(benchmark::kSecond);
BENCHMARK(BM_Batch)->Arg(6)->Arg(30)->Arg(60)->Iterations(1)->Unit(benchmark::kSecond);

}  // namespace
}  // namespace camsonar

BENCHMARK_MAIN();
