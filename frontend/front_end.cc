#include "frontend/front_end.h"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <stdexcept>

#include "io/csv.h"
#include "io/frame_reader.h"
#include "io/input_error.h"
#include "models/box_model.h"
#include "sonar/sonar_gpr_model.h"

namespace camsonar {
namespace {

std::vector<Measurement> LocaliseAll(const Run& run, const std::string& sonar_model,
                                     const SonarLocaliserOptions& options,
                                     SonarLocaliserStats* stats) {
  const SonarGprModel model = SonarGprModel::Load(sonar_model);
  model.CheckGeometry(run.config.sonar, run.dir + "/run.yaml");
  const SonarLocaliser loc(model, run.config.sonar.speed_of_sound_mps, options);
  std::vector<Measurement> fixes;
  for (const SonarReading& r : run.sonar)
    if (const auto fix = loc.Localise(r, stats)) fixes.push_back(ToMeasurement(*fix));
  return fixes;
}

}  // namespace

void WriteTrackerFrames(const std::vector<FrontEndStats::Frame>& frames, const std::string& path) {
  CsvWriter w(path, {"t", "u", "v", "w", "h", "pce", "s2d", "sigma2d", "sk", "lost", "redetected"});
  for (const FrontEndStats::Frame& fr : frames) {
    const TrackerOutput& o = fr.out;
    w.Field(fr.t, 6).Field(o.box.u, 3).Field(o.box.v, 3).Field(o.box.w, 3).Field(o.box.h, 3);
    w.Field(o.pce, 5).Field(o.s2d, 5).Field(o.sigma2d, 6).Field(o.sk, 5);
    w.Field(static_cast<long>(o.lost)).Field(static_cast<long>(o.redetected));
    w.EndRow();
  }
  w.Close();
}

std::vector<Measurement> RunFrontEnds(const Run& run, const std::string& sonar_model,
                                      const FrontEndOptions& o, SteeringFilter* steering,
                                      FrontEndStats* stats) {
  const RunConfig& c = run.config;
  std::vector<Measurement> sonar;
  if (o.sonar) sonar = LocaliseAll(run, sonar_model, o.localiser, &stats->sonar);
  if (!o.camera) return sonar;
  if (!steering) throw std::logic_error("RunFrontEnds: the tracker needs a steering filter");

  const auto init_box =
      BoxFromPodPosition(c.camera, c.initial_position, c.person_height_m);  // eq. (initial)
  if (!init_box)
    throw InputError(run.dir + "/run.yaml", 0,
                     "person.initial_position does not project into the camera");
  KcfTracker tracker(o.tracker, c.camera);
  FrameReader frames(run);
  std::vector<Measurement> log;
  size_t next_sonar = 0;
  for (size_t i = 0; i < run.frames.size(); ++i) {
    const double t = run.frames[i].t;
    while (next_sonar < sonar.size() && sonar[next_sonar].t <= t) {
      steering->Add(sonar[next_sonar]);
      log.push_back(sonar[next_sonar++]);
    }
    const cv::Mat frame = frames.Read(i);
    ++stats->frames;
    const auto t0 = std::chrono::steady_clock::now();
    if (i == 0) {
      tracker.Init(frame, *init_box);
      TrackerOutput first;
      first.box = *init_box;
      first.pce = 1;
      first.lost = false;
      first.z = Eigen::Vector2d(init_box->u, init_box->v);
      stats->per_frame.push_back({t, first});
      continue;
    }
    TrackerPrior prior;
    Eigen::Vector3d x;
    Eigen::Matrix3d P;
    if (steering->Predict(t, &x, &P))
      prior = PixelPriorFromPosition(c.camera, x, P, c.person_height_m, init_box->h, o.sigma_3d);
    TrackerOutput out = tracker.Update(frame, prior.valid ? &prior : nullptr);
    if (!out.lost && !PlausibleBox(out.box, c.camera, prior, init_box->h)) {
      out.lost = true;
      ++stats->implausible;
    }
    stats->tracker_seconds +=
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    stats->per_frame.push_back({t, out});
    stats->redetections += out.redetected;
    if (out.lost) {
      ++stats->lost_frames;
      continue;
    }
    const Measurement m = CameraMeasurement(t, out);
    steering->Add(m);
    log.push_back(m);
    ++stats->camera_measurements;
  }
  while (next_sonar < sonar.size()) log.push_back(sonar[next_sonar++]);
  stats->prior_resets = steering->resets();
  return log;
}

}  // namespace camsonar
