// Frames per second of the whole vision front end (features, KCF, PCE, DSST) on 640x480 frames
// of the indoor scene, target about 60x150 px, one core; OpenCV's CSRT and KCF in the same run.
// Target: >= 300 frames/s. Frames are rendered and decoded before timing.
#include <benchmark/benchmark.h>

#include <opencv2/tracking.hpp>

#include "sim/render.h"
#include "sim/world.h"
#include "vision/features.h"
#include "vision/kcf_tracker.h"

namespace camsonar {
namespace {

struct Frames {
  std::vector<cv::Mat> images;
  std::vector<PixelBox> truth;
  CameraModel camera;
  Frames() {
    const Scene scene = LoadScene(std::string(CAMSONAR_DATA_DIR) + "/scenes/indoor.yaml");
    const World world(scene, 20, 2, false);
    const RunConfig config = RunConfigForScene(scene, world.PodInRobot(0));
    camera = config.camera;
    Renderer renderer(scene, world, config.camera, 2);
    for (int i = 0; i < 200; ++i) {
      cv::Mat img;
      PixelBox box;
      double visible;
      renderer.Render(i * 0.04, &img, &box, &visible);
      images.push_back(img);
      truth.push_back(box);
    }
  }
};

const Frames& Data() {
  static const Frames f;
  return f;
}

// Arg: the Color Names reduction (0 first columns, 1 PCA at initialisation = default, 2 adaptive).
void BM_CamsonarTracker(benchmark::State& state) {
  const Frames& f = Data();
  TrackerOptions o;
  o.color_names_reduction = static_cast<ColorNamesReduction>(state.range(0));
  KcfTracker t(o, f.camera);
  t.Init(f.images[0], f.truth[0]);
  size_t i = 1;
  for (auto _ : state) {
    benchmark::DoNotOptimize(t.Update(f.images[i]));
    if (++i == f.images.size()) {
      state.PauseTiming();
      t.Init(f.images[0], f.truth[0]);
      i = 1;
      state.ResumeTiming();
    }
  }
  state.SetItemsProcessed(state.iterations());
  state.counters["box_w"] = f.truth[0].w;
  state.counters["box_h"] = f.truth[0].h;
}

template <typename Make>
void RunOpenCv(benchmark::State& state, Make make) {
  const Frames& f = Data();
  const PixelBox& b = f.truth[0];
  const cv::Rect init(static_cast<int>(b.u - b.w / 2), static_cast<int>(b.v - b.h / 2),
                      static_cast<int>(b.w), static_cast<int>(b.h));
  cv::Ptr<cv::Tracker> t = make();
  t->init(f.images[0], init);
  size_t i = 1;
  cv::Rect r;
  for (auto _ : state) {
    benchmark::DoNotOptimize(t->update(f.images[i], r));
    if (++i == f.images.size()) {
      state.PauseTiming();
      t = make();
      t->init(f.images[0], init);
      i = 1;
      state.ResumeTiming();
    }
  }
  state.SetItemsProcessed(state.iterations());
}

void BM_OpenCvCsrt(benchmark::State& state) {
  RunOpenCv(state, [] { return cv::TrackerCSRT::create(); });
}
void BM_OpenCvKcf(benchmark::State& state) {
  RunOpenCv(state, [] { return cv::TrackerKCF::create(); });
}

// The feature extractor alone, on the two patch sizes one update computes: the KCF window
// (resampled to at most 128 px a side; 40x128 for the benchmark's person) and a DSST scale
// sample (about 512 px of target, 16x36; 17 of them per update). Args: width, height.
void BM_Fhog(benchmark::State& state) {
  const Frames& f = Data();
  const PixelBox& b = f.truth[0];
  const int w = static_cast<int>(state.range(0)), h = static_cast<int>(state.range(1));
  const cv::Mat patch =
      f.images[0](cv::Rect(static_cast<int>(b.u - w / 2), static_cast<int>(b.v - h / 2), w, h))
          .clone();
  for (auto _ : state) benchmark::DoNotOptimize(ComputeFhog(patch, 4));
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_Fhog)->Args({40, 128})->Args({16, 36})->Unit(benchmark::kMicrosecond);

BENCHMARK(BM_CamsonarTracker)->Arg(1)->Arg(0)->Arg(2)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_OpenCvCsrt)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_OpenCvKcf)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace camsonar

BENCHMARK_MAIN();
