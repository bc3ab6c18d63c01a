#include "sim/simulate.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <optional>

#include "io/calibration_file.h"
#include "io/input_error.h"
#include "io/mjpeg_avi_writer.h"
#include "io/run.h"
#include "sim/render.h"
#include "sim/sonar_sim.h"
#include "sim/world.h"

namespace camsonar {
namespace {

enum Stream : uint64_t {
  kStamps = 30,
  kSonarNoise,
  kMeasurementNoise,
  kTruthMotion,
  kCalibration,
  kSonarSurroundings
};

// Nominal rate plus jitter; the jitter is bounded so stamps stay strictly increasing.
std::vector<double> Stamps(double rate_hz, double jitter_s, double offset_s, double duration_s,
                           Rng& rng) {
  std::vector<double> out;
  const double period = 1.0 / rate_hz;
  const double bound = 0.4 * period;
  for (long k = 0;; ++k) {
    const double nominal = offset_s + k * period;
    if (nominal >= duration_s) break;
    out.push_back(std::max(0.0, nominal + std::clamp(rng.Normal(0, jitter_s), -bound, bound)));
  }
  return out;
}

std::vector<double> MergeTimes(const std::vector<double>& a, const std::vector<double>& b) {
  std::vector<double> out(a);
  out.insert(out.end(), b.begin(), b.end());
  std::sort(out.begin(), out.end());
  out.erase(std::unique(out.begin(), out.end()), out.end());
  return out;
}

// The region a drawn walk is kept in, so that it stays observable for as long as the run
// lasts. A constant-velocity walk: 2-8 m ahead, within +-25 degrees, the pod 0.7 m below to
// 0.5 m above the receiver line. A random walk: 2-8 m ahead and inside the camera's image less
// a margin, across and up and down.
constexpr double kViewNearM = 2.0, kViewFarM = 8.0, kViewHalfAngleRad = 25.0 * M_PI / 180.0,
                 kViewLowM = -0.7, kViewHighM = 0.5, kViewMarginPx = 20.0;

// How far (pixels) the pod at p projects outside the image less the margin along image axis
// `axis` (0: u, 1: v); far outside behind the camera.
double PixelsOutside(const CameraModel& cam, const Eigen::Vector3d& p, int axis) {
  Eigen::Vector2d uv;
  if (!ProjectToPixel(cam, p, &uv)) return 1e9;
  const double hi = (axis == 0 ? cam.width : cam.height) - kViewMarginPx;
  return std::max({0.0, kViewMarginPx - uv(axis), uv(axis) - hi});
}

// A random walk's step that would leave the region is taken the other way instead: its length
// is kept, only its sign turns (per axis). The step's density given the position is then the
// Gaussian's times a factor 0, 1 or 2 that does not depend on q, so the truth's increments give
// exactly the random walk's likelihood for q; mirroring the position instead shortens every step
// that crosses an edge and biased q low (by 3.5% on the calibration study's runs). The region is
// the camera's whole view rather than a band of pod heights because every turn is a departure
// from the motion model the estimators assume: with the pod held within 1.2 m of height, the
// turns up and down biased the camera's noise factor estimated without the truth by +0.8 of its
// bound (docs/calibration.md).
void StepInsideView(const CameraModel& cam, Eigen::Vector3d* p, const Eigen::Vector3d& step,
                    long* count) {
  // Of +d and -d along `axis`, the one that ends nearer the region (inside when either does).
  auto pick = [&](int axis, auto outside) {
    Eigen::Vector3d plus = *p, minus = *p;
    plus(axis) += step(axis);
    minus(axis) -= step(axis);
    const double out_plus = outside(plus);
    if (out_plus > 0 && outside(minus) < out_plus) {
      ++*count;
      *p = minus;
    } else {
      *p = plus;
    }
  };
  pick(0, [](const Eigen::Vector3d& q) {
    return std::max({0.0, kViewNearM - q.x(), q.x() - kViewFarM});
  });
  pick(1, [&](const Eigen::Vector3d& q) { return PixelsOutside(cam, q, 0); });
  pick(2, [&](const Eigen::Vector3d& q) { return PixelsOutside(cam, q, 1); });
}

// A constant-velocity walk is mirrored back at the region's edges, position and velocity. Between
// reflections the motion model is exact.
void ReflectIntoView(Eigen::Vector3d* p, Eigen::Vector3d* v, long* count) {
  auto mirror = [&](double* x, double* vx, double lo, double hi) {
    for (int i = 0; i < 4 && (*x < lo || *x > hi); ++i) {
      *x = *x < lo ? 2 * lo - *x : 2 * hi - *x;
      *vx = -*vx;
      ++*count;
    }
    *x = std::clamp(*x, lo, hi);
  };
  mirror(&p->x(), &v->x(), kViewNearM, kViewFarM);
  const double half_width = p->x() * std::tan(kViewHalfAngleRad);
  mirror(&p->y(), &v->y(), -half_width, half_width);
  mirror(&p->z(), &v->z(), kViewLowM, kViewHighM);
}

std::string Describe(const Scene& scene, const SimulateOptions& o) {
  std::string d = "simulated by camsonar from scene '" + scene.name + "', seed " +
                  std::to_string(o.seed) + ", " + std::to_string(o.duration_s) + " s";
  if (o.follow_robot) {
    d += o.steering && o.mode == SimulationMode::kRendered
             ? "; the robot followed its own estimate"
             : "; the robot followed the true position";
  }
  if (!o.command_line.empty()) d += "; command: " + o.command_line;
  return d;
}

bool Perturbed(const SimulateOptions& o) {
  return o.perturb_extrinsics_deg != 0 || o.perturb_extrinsics_m != 0 || o.time_offset_s != 0 ||
         o.noise_scale_camera != 1 || o.noise_scale_sonar != 1 || o.perturb_sonar_origin_m != 0;
}

// What run.yaml will say: the true extrinsics with the injected errors. Writes the true values
// (and the scene's process noise where the truth is drawn from a motion model) beside it.
RunConfig PerturbedConfig(const RunConfig& truth, const Scene& scene, const SimulateOptions& o,
                          OutputDir& out) {
  if (!Perturbed(o)) return truth;
  Rng rng(o.seed, kCalibration);
  auto direction = [&]() {
    Eigen::Vector3d d(rng.Normal(), rng.Normal(), rng.Normal());
    return Eigen::Vector3d(d.norm() > 0 ? d.normalized() : Eigen::Vector3d::UnitX());
  };
  RunConfig c = truth;
  const Eigen::Vector3d axis = direction(), shift = direction();
  c.camera.R_cam_robot =
      Eigen::AngleAxisd(o.perturb_extrinsics_deg * M_PI / 180, axis).toRotationMatrix() *
      truth.camera.R_cam_robot;
  c.camera.t_cam_robot = truth.camera.t_cam_robot + o.perturb_extrinsics_m * shift;
  // Drawn after the camera's, so that runs without it keep their draws.
  const Eigen::Vector3d receivers_shift = direction();
  if (o.perturb_sonar_origin_m != 0)
    for (Eigen::Vector3d& r : c.sonar.receivers) r += o.perturb_sonar_origin_m * receivers_shift;
  CalibrationFile f;
  f.has_extrinsics = true;
  f.R_cam_robot = truth.camera.R_cam_robot;
  f.t_cam_robot = truth.camera.t_cam_robot;
  f.has_time_offset = true;
  f.time_offset_s = o.time_offset_s;
  f.q = o.truth_motion == TruthMotion::kRandomWalk         ? scene.random_walk_q
        : o.truth_motion == TruthMotion::kConstantVelocity ? scene.constant_velocity_q
                                                           : 0;
  f.has_scales = true;
  f.camera_scale = o.noise_scale_camera;
  f.sonar_scale = o.noise_scale_sonar;
  f.has_receivers = o.perturb_sonar_origin_m != 0;
  f.receivers = truth.sonar.receivers;
  WriteCalibrationFile(f, out.File("calibration_truth.yaml"));
  return c;
}

SimulationSummary SimulateRendered(const Scene& scene, const SimulateOptions& o, OutputDir& out) {
  SimulationSummary summary;
  World world(scene, o.duration_s, o.seed, o.follow_robot);
  RunConfig config = RunConfigForScene(scene, world.PodInRobot(0));
  config.description = Describe(scene, o);
  config.frame_source = FrameSource::kVideo;
  config.video_file = "frames.avi";

  Rng stamps(o.seed, kStamps), sonar_rng(o.seed, kSonarNoise),
      surroundings_rng(o.seed, kSonarSurroundings);
  const std::vector<double> frame_t =
      Stamps(scene.camera_rate_hz, scene.camera_jitter_s, 0.0, o.duration_s, stamps);
  const std::vector<double> sonar_t =
      Stamps(scene.sonar_rate_hz, scene.sonar_stamp_jitter_s, 0.1, o.duration_s, stamps);

  Renderer renderer(scene, world, config.camera, o.seed);
  std::optional<MjpegAviWriter> video;
  if (o.write_video) {
    video.emplace(out.File(config.video_file), scene.camera_rate_hz,
                  cv::Size(config.camera.width, config.camera.height), scene.jpeg_quality);
  }

  std::vector<FrameStamp> frames;
  std::vector<SonarReading> readings;
  std::vector<TruthSample> truth;
  const std::vector<double> truth_t = MergeTimes(frame_t, sonar_t);
  size_t next_frame = 0, next_sonar = 0;
  cv::Mat image;
  double last_report = 0;
  ClosedLoopSteering* const loop = o.follow_robot ? o.steering : nullptr;
  RobotCommand command;  // held from one sample to the next
  EstimateFollower follower(scene);
  if (loop) {
    world.StartClosedLoop();
    loop->Start(config);
  }
  for (double t : truth_t) {
    if (loop) world.AdvanceTo(t, command);
    TruthSample s;
    s.t = t;
    s.position = world.PodInRobot(t);
    const bool is_frame = next_frame < frame_t.size() && frame_t[next_frame] == t;
    renderer.Render(t, is_frame ? &image : nullptr, &s.box, &s.visible);
    const bool is_sonar = next_sonar < sonar_t.size() && sonar_t[next_sonar] == t;
    if (is_sonar) {
      const AcousticWorld acoustics = world.AcousticsAt(t);
      readings.push_back(SimulateSonarReading(scene, config.sonar, t, s.position,
                                              world.HeadingInRobot(t), sonar_rng,
                                              {&acoustics, &surroundings_rng}));
      ++next_sonar;
      if (loop) loop->OnSonar(readings.back());
    }
    if (is_frame) {
      frames.push_back({static_cast<long>(next_frame), t});
      if (video) video->Write(image);
      ++next_frame;
      if (loop) loop->OnFrame(t, image);
    }
    if (loop) {
      const std::optional<ClosedLoopSteering::Target> target = loop->TargetAt(t);
      command = follower.Command(t, target);
    }
    truth.push_back(s);
    if (o.progress && t - last_report >= 5.0) {
      o.progress(t, o.duration_s);
      last_report = t;
    }
  }
  if (video) video->Close();
  if (!o.write_video) config.frame_source = FrameSource::kNone;

  WriteRunConfig(PerturbedConfig(config, scene, o, out), out.File("run.yaml"));
  for (FrameStamp& f : frames) f.t += o.time_offset_s;  // the camera's own clock
  if (o.write_video) WriteFramesCsv(frames, out.File("frames.csv"));
  WriteSonarCsv(readings, out.File("sonar.csv"));
  WriteTruthCsv(truth, out.File("truth.csv"));
  summary.frames = static_cast<int>(frames.size());
  summary.sonar_readings = static_cast<int>(readings.size());
  return summary;
}

SimulationSummary SimulateMeasurements(const Scene& scene, const SimulateOptions& o,
                                       OutputDir& out) {
  SimulationSummary summary;
  World world(scene, o.duration_s, o.seed, o.follow_robot);
  RunConfig config = RunConfigForScene(scene, world.PodInRobot(0));
  config.description = Describe(scene, o) + "; measurements only";
  config.frame_source = FrameSource::kNone;

  Rng stamps(o.seed, kStamps), noise(o.seed, kMeasurementNoise), motion(o.seed, kTruthMotion);
  const std::vector<double> cam_t =
      Stamps(scene.camera_rate_hz, scene.camera_jitter_s, 0.0, o.duration_s, stamps);
  const std::vector<double> sonar_t =
      Stamps(scene.sonar_rate_hz, scene.sonar_stamp_jitter_s, 0.1, o.duration_s, stamps);
  const std::vector<double> times = MergeTimes(cam_t, sonar_t);

  // The true trajectory at every measurement time, drawn exactly from the chosen motion model.
  std::vector<Eigen::Vector3d> position(times.size());
  Eigen::Vector3d p = config.initial_position, v = Eigen::Vector3d::Zero();
  long reflections = 0;
  for (size_t k = 0; k < times.size(); ++k) {
    const double dt = k ? times[k] - times[k - 1] : 0.0;
    switch (o.truth_motion) {
      case TruthMotion::kScene:
        p = world.PodInRobot(times[k]);
        break;
      case TruthMotion::kRandomWalk: {  // x_k = x_{k-1} + w, w ~ N(0, q dt I)
        Eigen::Vector3d w;
        for (int i = 0; i < 3; ++i) w(i) = std::sqrt(scene.random_walk_q * dt) * motion.Normal();
        StepInsideView(config.camera, &p, w, &reflections);
        break;
      }
      case TruthMotion::kConstantVelocity: {
        // White-noise acceleration, exact discretisation per axis:
        // Q = q [dt^3/3, dt^2/2; dt^2/2, dt], drawn through its Cholesky factor.
        const double q = scene.constant_velocity_q;
        for (int i = 0; i < 3; ++i) {
          const double a = std::sqrt(q * dt * dt * dt / 3.0);
          const double e1 = motion.Normal(), e2 = motion.Normal();
          const double dp = a * e1;
          const double dv =
              dt > 0 ? (q * dt * dt / 2.0) / a * e1 +
                           std::sqrt(q * dt - std::pow(q * dt * dt / 2.0, 2) / (a * a)) * e2
                     : 0.0;
          p(i) += v(i) * dt + dp;
          v(i) += dv;
        }
        break;
      }
    }
    if (o.truth_motion == TruthMotion::kConstantVelocity) ReflectIntoView(&p, &v, &reflections);
    if (p.cwiseAbs().maxCoeff() > kMaxPositionM) {
      throw std::invalid_argument("the drawn truth drifted beyond " +
                                  std::to_string(kMaxPositionM) +
                                  " m at t = " + std::to_string(times[k]) +
                                  " s: shorten --duration_s or lower the scene's motion noise");
    }
    position[k] = p;
  }

  std::vector<Measurement> log;
  std::vector<TruthSample> truth;
  size_t ci = 0, si = 0;
  const double sc = scene.measurement_camera_sigma_px, ss = scene.measurement_sonar_sigma_m;
  const Eigen::Vector3d origin = config.sonar.Origin();
  for (size_t k = 0; k < times.size(); ++k) {
    const double t = times[k];
    const Eigen::Vector3d& x = position[k];
    TruthSample s;
    s.t = t;
    s.position = x;
    s.box = {std::nan(""), std::nan(""), std::nan(""), std::nan("")};
    if (const auto box = BoxFromPodPosition(config.camera, x, config.person_height_m)) {
      s.box = *box;
      // Fraction of the model box inside the image (nothing occludes in this mode).
      const double x0 = std::max(0.0, box->u - box->w / 2),
                   x1 = std::min<double>(config.camera.width, box->u + box->w / 2);
      const double y0 = std::max(0.0, box->v - box->h / 2),
                   y1 = std::min<double>(config.camera.height, box->v + box->h / 2);
      s.visible = (x1 > x0 && y1 > y0) ? (x1 - x0) * (y1 - y0) / (box->w * box->h) : 0.0;
    }
    truth.push_back(s);
    // Noise is drawn for every stamp, used or not, so visibility never shifts later draws.
    if (ci < cam_t.size() && cam_t[ci] == t) {
      const double n0 = noise.Normal(), n1 = noise.Normal();
      Eigen::Vector2d uv;
      if (ProjectToPixel(config.camera, x, &uv) && uv.x() >= 0 && uv.y() >= 0 &&
          uv.x() < config.camera.width && uv.y() < config.camera.height) {
        Measurement m;
        m.t = t + o.time_offset_s;  // the camera's own clock
        m.arrival_t = t + scene.camera_latency_s + o.time_offset_s;
        m.sensor = Sensor::kCamera;
        m.z = uv + sc * std::sqrt(o.noise_scale_camera) * Eigen::Vector2d(n0, n1);
        m.covariance = sc * sc * Eigen::Matrix2d::Identity();
        log.push_back(m);
      }
      ++ci;
    }
    if (si < sonar_t.size() && sonar_t[si] == t) {
      const double n0 = noise.Normal(), n1 = noise.Normal();
      const Eigen::Vector2d h = SonarMeasurementModel<double>(x - origin);
      if (h.x() > 0.3) {
        Measurement m;
        m.t = t;
        m.arrival_t = t + scene.sonar_latency_s;
        m.sensor = Sensor::kSonar;
        m.z = h + ss * std::sqrt(o.noise_scale_sonar) * Eigen::Vector2d(n0, n1);
        m.covariance = ss * ss * Eigen::Matrix2d::Identity();
        log.push_back(m);
      }
      ++si;
    }
    if (o.progress && k % 20000 == 0) o.progress(t, o.duration_s);
  }
  std::stable_sort(log.begin(), log.end(), [](const Measurement& a, const Measurement& b) {
    return a.arrival_t < b.arrival_t;
  });
  if (reflections > 0)
    config.description +=
        "; truth turned back at the view's edges " + std::to_string(reflections) + " times";
  WriteRunConfig(PerturbedConfig(config, scene, o, out), out.File("run.yaml"));
  WriteMeasurementLog(log, out.File("measurements.csv"));
  WriteTruthCsv(truth, out.File("truth.csv"));
  summary.measurements = static_cast<int>(log.size());
  return summary;
}

SimulationSummary SimulateSweepRun(const Scene& scene, const SimulateOptions& o, OutputDir& out) {
  SimulationSummary summary;
  RunConfig config = RunConfigForScene(scene, Eigen::Vector3d(3, 0, 0));
  config.description = Describe(scene, o) + "; sonar calibration sweep";
  config.frame_source = FrameSource::kNone;
  const auto sweep = SimulateSweep(scene, config.sonar, o.seed, o.sweep_x_min, o.sweep_x_max,
                                   o.sweep_y_min, o.sweep_y_max, o.sweep_step, o.sweep_repeats);
  WriteRunConfig(config, out.File("run.yaml"));
  WriteSweepCsv(sweep, out.File("sweep.csv"));
  summary.sweep_samples = static_cast<int>(sweep.size());
  return summary;
}

}  // namespace

RobotCommand EstimateFollower::Command(double t,
                                       const std::optional<ClosedLoopSteering::Target>& target) {
  if (target && target->confident) {
    lost_since_ = -1;
    const double bearing = std::atan2(target->position.y(), target->position.x());
    if (bearing != 0) last_side_ = bearing > 0 ? 1 : -1;
    return FollowCommand(scene_, target->position);
  }
  if (lost_since_ < 0) lost_since_ = t;
  if (scene_.search_rate_rps > 0 && t - lost_since_ > scene_.search_after_s)
    return {0, last_side_ * scene_.search_rate_rps};
  if (!target) return {};
  return {0, FollowCommand(scene_, target->position).w};  // turn to face it, do not drive
}

SimulationSummary Simulate(const Scene& scene, const SimulateOptions& o,
                           const std::string& out_dir) {
  if (!(std::abs(o.perturb_extrinsics_deg) <= 90) || !(std::abs(o.perturb_extrinsics_m) <= 2) ||
      !(std::abs(o.time_offset_s) <= 5) || !(std::abs(o.perturb_sonar_origin_m) <= 2))
    throw std::invalid_argument(
        "perturbations: |extrinsics| at most 90 deg and 2 m, |time offset| at most 5 s, "
        "|sonar origin| at most 2 m");
  if (!(o.noise_scale_camera >= 0.01 && o.noise_scale_camera <= 100) ||
      !(o.noise_scale_sonar >= 0.01 && o.noise_scale_sonar <= 100))
    throw std::invalid_argument("noise scales must be in [0.01, 100]");
  if ((o.noise_scale_camera != 1 || o.noise_scale_sonar != 1) &&
      o.mode != SimulationMode::kMeasurementsOnly)
    throw std::invalid_argument(
        "--noise_scale_camera and --noise_scale_sonar need --measurements_only (a rendered "
        "run's noise is the front ends')");
  if (Perturbed(o) && o.mode == SimulationMode::kSweep)
    throw std::invalid_argument("a sweep takes no calibration perturbations");
  if (!(o.duration_s > 0 && o.duration_s <= 24 * 3600.0)) {
    throw std::invalid_argument("duration must be in (0, 86400] s");
  }
  const auto start = std::chrono::steady_clock::now();
  OutputDir out(out_dir);
  SimulationSummary summary;
  switch (o.mode) {
    case SimulationMode::kRendered:
      summary = SimulateRendered(scene, o, out);
      break;
    case SimulationMode::kMeasurementsOnly:
      summary = SimulateMeasurements(scene, o, out);
      break;
    case SimulationMode::kSweep:
      summary = SimulateSweepRun(scene, o, out);
      break;
  }
  out.Commit();
  summary.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return summary;
}

}  // namespace camsonar
