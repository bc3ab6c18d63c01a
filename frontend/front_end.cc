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

FrontEnds::FrontEnds(const RunConfig& c, const std::string& config_file,
                     const std::string& sonar_model, const FrontEndOptions& o,
                     SteeringFilter* steering, FrontEndStats* stats)
    : config_(c),
      o_(o),
      steering_(steering),
      stats_(stats),
      floor_z_(FloorZ(c)),
      registration_(o.standing_registration_s) {
  if (o.sonar) {
    model_ = std::make_unique<SonarGprModel>(SonarGprModel::Load(sonar_model));
    model_->CheckGeometry(c.sonar, config_file);
    localiser_ = std::make_unique<SonarLocaliser>(*model_, c.sonar.speed_of_sound_mps, o.localiser);
  }
  if (!o.camera) return;
  if (!steering) throw std::logic_error("FrontEnds: the tracker needs a steering filter");
  const auto init_box =
      BoxFromPodPosition(c.camera, c.initial_position, c.person_height_m);  // eq. (initial)
  if (!init_box)
    throw InputError(config_file, 0, "person.initial_position does not project into the camera");
  init_box_ = *init_box;
  tracker_ = std::make_unique<KcfTracker>(o.tracker, c.camera);
}

FrontEnds::~FrontEnds() = default;

void FrontEnds::OnSonar(const SonarReading& r) {
  if (!localiser_) return;
  const auto fix = localiser_->Localise(r, &stats_->sonar);
  if (!fix) return;
  const Measurement m = ToMeasurement(*fix);
  if (steering_ && tracker_) steering_->Add(m);
  log_.push_back(m);
}

void FrontEnds::OnFrame(double t, const cv::Mat& frame) {
  if (!tracker_) return;
  const RunConfig& c = config_;
  ++stats_->frames;
  const auto t0 = std::chrono::steady_clock::now();
  if (!started_) {
    started_ = true;
    tracker_->Init(frame, init_box_);
    TrackerOutput first;
    first.box = init_box_;
    first.pce = 1;
    first.lost = false;
    first.z = Eigen::Vector2d(init_box_.u, init_box_.v);
    stats_->per_frame.push_back({t, first});
    return;
  }
  TrackerPrior prior;
  Eigen::Vector3d x;
  Eigen::Matrix3d P;
  const bool predicted = steering_->Predict(t, &x, &P);
  if (predicted)
    prior = PixelPriorFromPosition(c.camera, x, P, c.person_height_m,
                                   o_.posture_scale ? floor_z_ : std::nan(""), init_box_.h,
                                   o_.sigma_3d);
  // The estimate is of the registered box; the tracker searches for its own template.
  const double offset = registration_.offset();
  if (prior.valid) prior.uv.y() += offset * prior.scale * init_box_.h;
  TrackerOutput out = tracker_->Update(frame, prior.valid ? &prior : nullptr);
  const double deviation =
      o_.standing_registration_s > 0 && o_.sonar && predicted
          ? StandingDeviation(out.box, c.camera, x, floor_z_, c.person_height_m)
          : std::nan("");
  out.box.v -= offset * out.box.h;
  out.z.y() = out.box.v;
  if (!out.lost && (!PlausibleBox(out.box, c.camera, prior, init_box_.h, o_.sonar) ||
                    (o_.feet_on_floor && predicted &&
                     !FeetOnTheFloor(out.box, c.camera, x, floor_z_, c.person_height_m)))) {
    out.lost = true;
    ++stats_->implausible;
  }
  stats_->tracker_seconds +=
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  stats_->per_frame.push_back({t, out});
  stats_->redetections += out.redetected;
  if (out.lost) {
    ++stats_->lost_frames;
    return;
  }
  registration_.Add(t, deviation);
  const Measurement m = CameraMeasurement(t, out);
  steering_->Add(m);
  log_.push_back(m);
  ++stats_->camera_measurements;
  stats_->prior_resets = steering_->resets();
}

std::vector<Measurement> RunFrontEnds(const Run& run, const std::string& sonar_model,
                                      const FrontEndOptions& o, SteeringFilter* steering,
                                      FrontEndStats* stats) {
  FrontEnds fe(run.config, run.dir + "/run.yaml", sonar_model, o, steering, stats);
  size_t next_sonar = 0;
  if (o.camera) {
    FrameReader frames(run);
    for (size_t i = 0; i < run.frames.size(); ++i) {
      const double t = run.frames[i].t;
      while (next_sonar < run.sonar.size() && run.sonar[next_sonar].t <= t)
        fe.OnSonar(run.sonar[next_sonar++]);
      fe.OnFrame(t, frames.Read(i));
    }
  }
  while (next_sonar < run.sonar.size()) fe.OnSonar(run.sonar[next_sonar++]);
  if (steering) stats->prior_resets = steering->resets();
  return fe.TakeLog();
}

}  // namespace camsonar
