// What `camsonar info` prints about a run: durations, rates, gaps, missing echoes, truth.
#pragma once

#include <string>

#include "io/run.h"

namespace camsonar {

struct StreamStats {
  int count = 0;
  double first_t = 0, last_t = 0;
  double mean_rate_hz = 0, median_dt_s = 0, max_dt_s = 0;
  int gaps = 0;  // intervals longer than 1.5x the nominal period
};

struct RunSummary {
  double duration_s = 0;
  StreamStats frames, sonar, camera_measurements, sonar_measurements;
  std::array<int, kNumReceivers> missing_echoes{};
  int sonar_unusable = 0;     // readings with fewer than two echoes
  int late_measurements = 0;  // arrived after a later-stamped one
  double max_latency_s = 0;
  // Truth, at frame times (all truth samples when the run has no frames).
  int truth_samples = 0;
  int hidden = 0, partial = 0, out_of_view = 0;  // visible < 0.05; 0.05-0.7; box centre off image
  int occlusion_episodes = 0;
  double occlusion_min_s = 0, occlusion_median_s = 0, occlusion_max_s = 0;
  double range_min_m = 0, range_max_m = 0, z_min_m = 0, z_max_m = 0;
};

RunSummary SummariseRun(const Run& run);
std::string FormatRunSummary(const Run& run, const RunSummary& summary);

}  // namespace camsonar
