// Localisations per second (target: >= 5,000 on one core), GPR beside the trilateration
// baseline, on readings of the indoor scene's walk with its delay, dropouts and multipath; and
// the model's load time beside OpenCV's parse of the same file.
#include <benchmark/benchmark.h>

#include <opencv2/core.hpp>

#include "sim/sonar_sim.h"
#include "sim/world.h"
#include "sonar/sonar_gpr_model.h"
#include "sonar/sonar_localiser.h"

namespace camsonar {
namespace {

struct Fixture {
  Scene scene = LoadScene(std::string(CAMSONAR_DATA_DIR) + "/scenes/indoor.yaml");
  RunConfig config = RunConfigForScene(scene, Eigen::Vector3d(3, 0, 0));
  SonarGprModel model =
      SonarGprModel::Load(std::string(CAMSONAR_DATA_DIR) + "/sonar/default_model.yaml");
  std::vector<SonarReading> readings;
  Fixture() {
    const World world(scene, 200, 5, false);
    Rng rng(5, 3);
    for (double t = 0.1; t < 200; t += 0.2) {
      readings.push_back(SimulateSonarReading(scene, config.sonar, t, world.PodInRobot(t),
                                              world.HeadingInRobot(t), rng));
    }
  }
};

const Fixture& Data() {
  static const Fixture f;
  return f;
}

void Run(benchmark::State& state, const RangeModel& model) {
  const Fixture& f = Data();
  const SonarLocaliser loc(model, f.config.sonar.speed_of_sound_mps);
  size_t i = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(loc.Localise(f.readings[i]));
    i = (i + 1) % f.readings.size();
  }
  state.SetItemsProcessed(state.iterations());
}

void BM_GprLocalise(benchmark::State& state) { Run(state, Data().model); }

void BM_TrilaterationLocalise(benchmark::State& state) {
  const Fixture& f = Data();
  const GeometricRangeModel straight(f.model.receiver_offsets(), f.model.geometric_sigma_m(),
                                     f.model.region());
  Run(state, straight);
}

// Loading the shipped model (every command that localises does it once), beside its peer,
// OpenCV's parse of the same file alone: what is above the peer is our checking and the
// prediction maps.
const std::string kModelPath = std::string(CAMSONAR_DATA_DIR) + "/sonar/default_model.yaml";

void BM_SonarModelLoad(benchmark::State& state) {
  for (auto _ : state) benchmark::DoNotOptimize(SonarGprModel::Load(kModelPath));
}

void BM_OpenCvParseModelOnly(benchmark::State& state) {
  for (auto _ : state) {
    cv::FileStorage fs(kModelPath, cv::FileStorage::READ);
    benchmark::DoNotOptimize(fs.root().size());
  }
}

BENCHMARK(BM_GprLocalise);
BENCHMARK(BM_TrilaterationLocalise);
BENCHMARK(BM_SonarModelLoad)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_OpenCvParseModelOnly)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace camsonar

BENCHMARK_MAIN();
