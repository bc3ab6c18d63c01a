#include "apps/front_end.h"

#include <chrono>
#include <cmath>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/videoio.hpp>
#include <stdexcept>

#include "estimator/tracking_prior.h"
#include "io/input_error.h"
#include "problems/sensor_models.h"
#include "sonar/sonar_gpr_model.h"

namespace camsonar {
namespace {

// eq. (scale_3d): the person's projected height at x over the initial height, and its standard
// deviation with P propagated through it (numerically).
void PredictScale(const CameraModel& cam, const Eigen::Vector3d& x, const Eigen::Matrix3d& P,
                  double height, double initial_h, double* s, double* sigma) {
  auto scale_at = [&](const Eigen::Vector3d& p) {
    const auto box = BoxFromPodPosition(cam, p, height);
    return box ? box->h / initial_h : std::nan("");
  };
  *s = scale_at(x);
  Eigen::RowVector3d J;
  for (int i = 0; i < 3; ++i) {
    Eigen::Vector3d d = Eigen::Vector3d::Zero();
    d(i) = 1e-4;
    J(i) = (scale_at(x + d) - scale_at(x - d)) / 2e-4;
  }
  *sigma = std::sqrt(std::max(0.0, (J * P * J.transpose())(0, 0)));
}

}  // namespace

void WriteTrackerFrames(const std::vector<FrontEndStats::Frame>& frames, const std::string& path) {
  std::ofstream f(path);
  f << "t,u,v,w,h,pce,s2d,sigma2d,sk,lost,redetected\n";
  char buf[256];
  for (const FrontEndStats::Frame& fr : frames) {
    const TrackerOutput& o = fr.out;
    std::snprintf(buf, sizeof buf, "%.6f,%.3f,%.3f,%.3f,%.3f,%.5f,%.5f,%.6f,%.5f,%d,%d\n", fr.t,
                  o.box.u, o.box.v, o.box.w, o.box.h, o.pce, o.s2d, o.sigma2d, o.sk,
                  static_cast<int>(o.lost), static_cast<int>(o.redetected));
    f << buf;
  }
  if (!f) throw std::runtime_error("cannot write " + path);
}

std::vector<Measurement> RunFrontEnds(const camsonar::Run& run, const std::string& sonar_model,
                                      const TrackerOptions& tracker_options, bool use_camera,
                                      bool use_sonar, FrontEndStats* stats,
                                      const std::string& sigma_3d) {
  if (sigma_3d != "propagated" && sigma_3d != "paper") {
    throw std::invalid_argument("--sigma_3d must be propagated or paper");
  }
  const RunConfig& c = run.config;
  std::vector<Measurement> sonar;
  if (use_sonar) {
    const SonarGprModel model = SonarGprModel::Load(sonar_model);
    model.CheckGeometry(c.sonar, run.dir + "/run.yaml");
    const SonarLocaliser loc(model, c.sonar.speed_of_sound_mps);
    for (const SonarReading& r : run.sonar)
      if (const auto fix = loc.Localise(r, &stats->sonar)) sonar.push_back(ToMeasurement(*fix));
  }
  if (!use_camera) return sonar;

  // The paper's EKF, random walk, supplies each frame's prior.
  const SensorSuite sensors = SensorSuite::FromModels(c.camera, c.sonar);
  EstimatorOptions eo;
  eo.initial_position = c.initial_position;
  TrackingPriorOptions po;
  po.ekf = eo;
  TrackingPrior filter(sensors, po);
  const auto init_box =
      BoxFromPodPosition(c.camera, c.initial_position, c.person_height_m);  // eq. (initial)
  if (!init_box)
    throw InputError(run.dir + "/run.yaml", 0,
                     "person.initial_position does not project into the camera");
  std::fprintf(stderr, "  tracker options: %s\n", tracker_options.ToString().c_str());
  KcfTracker tracker(tracker_options, c.camera);
  cv::VideoCapture cap;
  if (c.frame_source == FrameSource::kVideo) {
    cap.open(run.dir + "/" + c.video_file, cv::CAP_ANY);
    if (!cap.isOpened()) throw InputError(run.dir + "/" + c.video_file, 0, "cannot open video");
  }
  std::vector<Measurement> log;
  size_t next_sonar = 0, next_truth = 0;
  for (size_t i = 0; i < run.frames.size(); ++i) {
    const double t = run.frames[i].t;
    while (next_sonar < sonar.size() && sonar[next_sonar].t <= t) {
      filter.Add(sonar[next_sonar]);
      log.push_back(sonar[next_sonar++]);
    }
    cv::Mat frame;
    if (cap.isOpened()) {
      cap.read(frame);
    } else {
      frame = cv::imread(FrameImagePath(run, run.frames[i].index), cv::IMREAD_COLOR);
    }
    if (frame.empty()) throw InputError(run.dir, 0, "cannot read frame " + std::to_string(i));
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
    // The prior: the EKF's prediction at this frame, projected.
    TrackerPrior prior;
    Eigen::Vector3d x;
    Eigen::Matrix3d P;
    if (filter.Predict(t, &x, &P)) {
      Eigen::Vector2d uv;
      Eigen::Matrix<double, 2, 3> H;
      if (sensors.For(Sensor::kCamera).Predict(x, &uv, &H)) {
        prior.valid = true;
        prior.uv = uv;
        prior.covariance = H * P * H.transpose();
        PredictScale(c.camera, x, P, c.person_height_m, init_box->h, &prior.scale,
                     &prior.scale_sigma);
        if (sigma_3d == "paper") prior.scale_sigma = std::sqrt(P(2, 2));  // sigma_3D = sqrt(P(3,3))
        if (!std::isfinite(prior.scale)) prior.scale_sigma = 0;
      }
    }
    const TrackerOutput out = tracker.Update(frame, prior.valid ? &prior : nullptr);
    stats->tracker_seconds +=
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    stats->per_frame.push_back({t, out});
    stats->redetections += out.redetected;
    if (out.lost) {
      ++stats->lost_frames;
      continue;
    }
    if (run.has_truth) {
      while (next_truth < run.truth.size() && run.truth[next_truth].t < t - 1e-9) ++next_truth;
      if (next_truth < run.truth.size() && std::abs(run.truth[next_truth].t - t) < 1e-6 &&
          run.truth[next_truth].visible > 0.9) {
        const PixelBox& tb = run.truth[next_truth].box;
        stats->scale_error += std::abs(out.box.h / tb.h - 1.0);
        stats->centre_error_px += std::hypot(out.box.u - tb.u, out.box.v - tb.v);
        ++stats->scored_frames;
      }
    }
    Measurement m;
    m.t = m.arrival_t = t;
    m.sensor = Sensor::kCamera;
    m.z = out.z;
    m.covariance = out.Q;
    filter.Add(m);
    log.push_back(m);
    ++stats->camera_measurements;
  }
  while (next_sonar < sonar.size()) log.push_back(sonar[next_sonar++]);
  stats->prior_resets = filter.resets();
  if (stats->scored_frames > 0) {
    stats->scale_error /= stats->scored_frames;
    stats->centre_error_px /= stats->scored_frames;
  }
  return log;
}

}  // namespace camsonar
