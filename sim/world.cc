#include "sim/world.h"

#include <algorithm>
#include <cmath>
#include <memory>
#include <stdexcept>

namespace camsonar {
namespace {

double Wrap(double a) { return std::atan2(std::sin(a), std::cos(a)); }
double Clamp(double v, double lo, double hi) { return std::min(hi, std::max(lo, v)); }
Eigen::Vector2d Dir(double a) { return Eigen::Vector2d(std::cos(a), std::sin(a)); }
Eigen::Vector2d Perp(const Eigen::Vector2d& v) { return Eigen::Vector2d(-v.y(), v.x()); }

// Distance from q to the segment a-b.
double DistanceToSegment(const Eigen::Vector2d& q, const Eigen::Vector2d& a,
                         const Eigen::Vector2d& b) {
  const Eigen::Vector2d ab = b - a;
  const double u = Clamp((q - a).dot(ab) / ab.squaredNorm(), 0, 1);
  return (a + u * ab - q).norm();
}

// Person stream ids for Rng, fixed so that one part's draws never shift another's.
enum Stream : uint64_t {
  kMotion = 1,
  kHeight,
  kOcclusion,
  kDistractor,
  kClutter,
  kGait,
  kCrowd,
  kParked,
  kInterfererPods
};

Bgr RandomClothes(Rng& rng) {
  static const Bgr kPalette[] = {{30, 30, 30},   {200, 200, 200}, {40, 120, 40}, {150, 80, 30},
                                 {40, 160, 200}, {120, 40, 120},  {60, 60, 120}, {180, 150, 120},
                                 {30, 90, 160},  {100, 100, 100}};
  Bgr c = kPalette[rng.Integer(0, 9)];
  for (double& v : c) v = Clamp(v + rng.Normal(0, 12), 0, 255);
  return c;
}

}  // namespace

Eigen::Vector3d WorldToRobot(const Pose2& r, const Eigen::Vector3d& p) {
  const double c = std::cos(r.yaw), s = std::sin(r.yaw);
  const double dx = p.x() - r.x, dy = p.y() - r.y;
  return Eigen::Vector3d(c * dx + s * dy, -s * dx + c * dy, p.z());
}

World::~World() = default;

World::World(const Scene& scene, double duration_s, uint64_t seed, bool follow_robot)
    : scene_(scene), duration_(duration_s), follow_(follow_robot), seed_(seed) {
  Rng motion(seed, kMotion), height(seed, kHeight), occl(seed, kOcclusion),
      distr(seed, kDistractor), clutter(seed, kClutter), gait(seed, kGait), crowd(seed, kCrowd);
  PlaceWalls();
  Rng parked(seed, kParked);
  PlaceParked(parked);
  ScheduleHeight(height);
  ScheduleGait(gait);
  SimulateMotion(motion);
  PlaceOcclusions(occl);
  PlaceDistractors(distr, crowd);
  PlaceClutter(clutter);
  if (scene.interferer_pods > 0) {  // from their own stream: every other draw as before
    Rng pods(seed, kInterfererPods);
    for (Figure& f : figures_) {
      f.wears_pod = pods.Bernoulli(scene.interferer_pods);
      f.pod_rate_hz = scene.sonar_rate_hz * (1 + pods.Uniform(-0.03, 0.03));
      f.pod_phase_s = f.t_begin + pods.Uniform(0, 1 / f.pod_rate_hz);
    }
  }
}

void World::ScheduleHeight(Rng& rng) {
  height_phase_ = rng.Uniform(0, 2 * M_PI);
  auto schedule = [&](double per_min, double amp_lo, double amp_hi, double dur_lo, double dur_hi) {
    if (per_min <= 0) return;
    for (double t = 2.0 + rng.Exponential(per_min / 60.0); t < duration_;
         t += rng.Exponential(per_min / 60.0)) {
      const double d = rng.Uniform(dur_lo, dur_hi);
      height_events_.push_back({t, d, rng.Uniform(amp_lo, amp_hi)});
      t += d;
    }
  };
  schedule(scene_.crouch_per_min, -0.40, -0.25, 2.0, 4.0);
  schedule(scene_.raise_per_min, 0.12, 0.25, 1.5, 3.0);
}

void World::ScheduleGait(Rng& rng) {
  const Scene& s = scene_;
  // Each kind in turn, so that a scene without one draws nothing for it.
  auto schedule = [&](double per_min, const std::array<double, 2>& dur, auto&& add) {
    if (per_min <= 0) return;
    for (double t = 2.0 + rng.Exponential(per_min / 60.0); t < duration_;
         t += rng.Exponential(per_min / 60.0)) {
      const double d = rng.Uniform(dur[0], dur[1]);
      add(t, d);
      t += d;
    }
  };
  schedule(s.stops_per_min, s.stop_duration_s, [&](double t, double d) {
    gait_events_.push_back({t, d, 0.0});
  });
  schedule(s.sit_per_min, s.sit_duration_s, [&](double t, double d) {
    gait_events_.push_back({t - 0.5, d + 1.0, 0.0});  // stopped before going down
    height_events_.push_back({t, d, rng.Uniform(-0.55, -0.45), true});
  });
  schedule(s.runs_per_min, s.run_duration_s, [&](double t, double d) {
    gait_events_.push_back({t, d, s.run_speed_mps});
  });
}

// The walk and the robot, one kDt step at a time: the state between steps.
struct World::Motion {
  explicit Motion(const Rng& r) : rng(r) {}
  Rng rng;
  Pose2 robot;
  Eigen::Vector2d pos = Eigen::Vector2d::Zero(), waypoint = Eigen::Vector2d::Zero();
  double heading = 0, speed = 0, target_speed = 0, segment_time = 0, phase = 0;
  double blocked_s = 0;  // how long the walk's steps have been stopped by a wall
  // How near the robot the walk lets itself come on its way to the waypoint: the scene's
  // range_min_m, less while a person the robot has cornered walks past it (ReachableWaypoint).
  double keep_off_m = 0;
  size_t k = 0;  // the next sample to store
};

Eigen::Vector2d World::NewWaypoint(Motion& m, bool any_bearing) const {
  const Scene& s = scene_;
  const double hfov = std::atan2(s.camera.width / 2.0, s.camera.fx);
  Rng& rng = m.rng;
  double bearing = rng.Uniform(-1, 1) * s.max_bearing_deg * M_PI / 180.0;
  if (any_bearing) {
    bearing = rng.Uniform(-M_PI, M_PI);
  } else if (rng.Bernoulli(s.leave_view_prob)) {
    bearing = (rng.Bernoulli(0.5) ? 1 : -1) * (hfov + rng.Uniform(0.1, 0.45));
  }
  const double range = rng.Uniform(s.range_min_m + 0.5, s.range_max_m - 0.5);
  m.target_speed = rng.Uniform(s.speed_min_mps, s.speed_max_mps);
  m.segment_time = 0;
  return Eigen::Vector2d(m.robot.x, m.robot.y) + range * Dir(m.robot.yaw + bearing);
}

// A waypoint is drawn again while the way to it crosses a wall (or ends within 0.5 m of one) or
// passes nearer the robot than the keep-off distance, which would pin the walk against the
// robot. Where nothing in the robot's view can be reached (the end of a room ahead of the
// robot, a van the person stands against), the person turns back, as one leading a robot does:
// the waypoint is drawn at any bearing from the robot. Without that the walk stood still for
// good at a dead end, and a robot following it stood too.
//
// Where the robot has cornered the person (against a wall, at the keep-off distance, every way
// out passing nearer the robot), the person walks past it at arm's length, as people do: the
// way may then pass as near as kPassRobotM. A walk nearer the robot than range_min_m (after
// such a pass) takes no way that brings it nearer still, so the keep-off never jumps it away.
Eigen::Vector2d World::ReachableWaypoint(Motion& m) const {
  const Eigen::Vector2d robot(m.robot.x, m.robot.y);
  const double pass = std::min(kPassRobotM, scene_.range_min_m);
  // A walk held at the keep-off distance starts its way there: a way that leaves the robot is
  // open (without the tolerance, rounding blocked every one, and the last draw was taken).
  constexpr double kRoundingM = 1e-6;
  const double r = (m.pos - robot).norm();
  double keep_off = r > scene_.range_min_m - kRoundingM ? scene_.range_min_m : std::max(pass, r);
  auto blocked = [&](const Eigen::Vector2d& w) {
    return WalledOff(m.pos, w) || DistanceToSegment(robot, m.pos, w) < keep_off - kRoundingM;
  };
  Eigen::Vector2d w = NewWaypoint(m, false);
  for (int tries = 0; tries < 50 && blocked(w); ++tries) w = NewWaypoint(m, false);
  for (int tries = 0; tries < 50 && blocked(w); ++tries) w = NewWaypoint(m, true);
  if (blocked(w)) {
    keep_off = pass;
    for (int tries = 0; tries < 50 && blocked(w); ++tries) w = NewWaypoint(m, true);
  }
  m.keep_off_m = keep_off;
  return w;
}

World::Motion World::StartMotion(Rng& rng) {
  const Scene& s = scene_;
  const size_t n = static_cast<size_t>(std::ceil((duration_ + 1.0) / kDt)) + 1;
  person_.resize(n);
  robot_.resize(n);
  Motion m(rng);
  const double r0 = m.rng.Uniform(std::max(s.range_min_m + 0.8, 2.5), std::min(4.0, s.range_max_m));
  const double b0 = m.rng.Uniform(-0.15, 0.15);
  m.pos = r0 * Dir(b0);
  m.heading = m.rng.Uniform(-M_PI, M_PI);
  m.speed = m.rng.Uniform(s.speed_min_mps, s.speed_max_mps);
  m.target_speed = m.speed;
  m.keep_off_m = s.range_min_m;
  m.waypoint = ReachableWaypoint(m);
  return m;
}

void World::StepMotion(Motion& m, const RobotCommand* command) {
  const Scene& s = scene_;
  const size_t k = m.k++;
  const double t = k * kDt;
  // Store, then step: sample k is the state at t.
  PersonState& p = person_[k];
  p.heading = m.heading;
  p.speed = m.speed;
  p.gait_phase = m.phase;
  double z = 0.5 * s.person_height_m - s.sonar_height_m +
             0.04 * std::sin(2 * M_PI * t / 7.0 + height_phase_);
  double crouch = 0;
  for (const HeightEvent& e : height_events_) {
    if (t >= e.t0 && t <= e.t0 + e.duration) {
      const double bump = e.hold ? std::min({1.0, (t - e.t0) / 1.0, (e.t0 + e.duration - t) / 1.0})
                                 : 0.5 * (1 - std::cos(2 * M_PI * (t - e.t0) / e.duration));
      z += e.amplitude * bump;
      if (e.amplitude < 0) crouch += e.amplitude * bump;
    }
  }
  p.pod_world = Eigen::Vector3d(m.pos.x(), m.pos.y(), z);
  p.body_scale = Clamp(1.0 + crouch / (0.5 * s.person_height_m), 0.5, 1.0);
  robot_[k] = m.robot;

  // The person steers toward the waypoint with bounded turn rate and acceleration.
  m.segment_time += kDt;
  if ((m.waypoint - m.pos).norm() < 0.4 || m.segment_time > 12.0) m.waypoint = ReachableWaypoint(m);
  const Eigen::Vector2d to_wp = m.waypoint - m.pos;
  const double turn = s.turn_rate_rps * kDt;
  m.heading += Clamp(Wrap(std::atan2(to_wp.y(), to_wp.x()) - m.heading), -turn, turn);
  double want = m.target_speed, accel = 0.6;
  for (const GaitEvent& e : gait_events_) {
    if (t >= e.t0 && t <= e.t0 + e.duration) {
      // A stop (or a seat) wins over a run that overlaps it.
      want = accel == 2.0 ? std::min(want, e.speed) : e.speed;
      accel = 2.0;  // breaking into a run, or stopping, is quicker than drifting in pace
    }
  }
  m.speed += Clamp(want - m.speed, -accel * kDt, accel * kDt);
  const Eigen::Vector2d before = m.pos;
  m.pos += m.speed * kDt * Dir(m.heading);
  m.phase += 2 * M_PI * m.speed * kDt / 1.3;  // a 1.3 m stride
  // Keep 1.5 - 8 m (by default) from the robot, or the pass's arm's length (ReachableWaypoint).
  const Eigen::Vector2d robot_at(m.robot.x, m.robot.y);
  const Eigen::Vector2d rel = m.pos - robot_at;
  const double r = rel.norm();
  if (r < m.keep_off_m) {
    m.pos = robot_at + rel / r * m.keep_off_m;
    // The robot has come between the person and the waypoint: walk on elsewhere rather than
    // press against it (the walk stood pinned at the keep-off until its 12 s segment ran out).
    if (DistanceToSegment(robot_at, m.pos, m.waypoint) < m.keep_off_m - 0.1)
      m.waypoint = ReachableWaypoint(m);
  }
  if (r > s.range_max_m) {
    m.pos = robot_at + rel / r * s.range_max_m;
    // The robot has driven off and left the waypoint out of reach: walk on toward a new one
    // rather than strain at the far limit (12 s beside a robot chasing a phantom).
    if ((m.waypoint - robot_at).norm() > s.range_max_m - 0.1) m.waypoint = ReachableWaypoint(m);
  }
  // A wall: stop and turn, towards a new waypoint if the one headed for cannot be reached (a
  // new one at every blocked step kept the heading wandering at the wall for seconds), or if
  // turning right round has not freed the way.
  if (!barriers_.empty() && CrossesWall(before, m.pos, 0.25)) {
    m.pos = before;
    m.blocked_s += kDt;
    if (m.blocked_s > M_PI / s.turn_rate_rps + 0.5 || WalledOff(m.pos, m.waypoint)) {
      m.waypoint = ReachableWaypoint(m);
      m.blocked_s = 0;
    }
  } else {
    m.blocked_s = 0;
  }

  double v = 0, w = 0;
  if (command) {
    v = command->v;
    w = command->w;
  } else if (follow_) {  // the paper's proportional controller, on the true position
    const RobotCommand c =
        FollowCommand(scene_, WorldToRobot(m.robot, Eigen::Vector3d(m.pos.x(), m.pos.y(), 0)));
    v = c.v;
    w = c.w;
  }
  const Eigen::Vector2d from(m.robot.x, m.robot.y),
      to = from + v * kDt * Eigen::Vector2d(std::cos(m.robot.yaw), std::sin(m.robot.yaw));
  // The robot does not drive through a wall either: it stops short of one, and may turn. Nor
  // does it drive nearer the person than the walk keeps from it (a safety stop: a robot steering
  // on a wrong estimate drove into the person and pinned it against a van, outdoor-hard seed 5:
  // 0.57 m apart for 45 s).
  const double gap = (to - m.pos).norm();
  const bool runs_down = gap < s.range_min_m && gap < (from - m.pos).norm();
  if (!runs_down && (barriers_.empty() || !CrossesWall(from, to, 0.3))) {
    m.robot.x = to.x();
    m.robot.y = to.y();
  }
  m.robot.yaw = Wrap(m.robot.yaw + w * kDt);
}

void World::SimulateMotion(Rng& rng) {
  Motion m = StartMotion(rng);
  while (m.k < person_.size()) StepMotion(m, nullptr);
}

void World::StartClosedLoop() {
  Rng rng(seed_, kMotion);
  closed_loop_ = std::make_unique<Motion>(StartMotion(rng));
}

void World::AdvanceTo(double t, const RobotCommand& command) {
  if (!closed_loop_) throw std::logic_error("World::AdvanceTo before StartClosedLoop");
  // Person(t) interpolates samples i and i + 1, i = floor(t / kDt); the renderer also looks
  // kLookAheadS ahead (motion blur), so the command acts that much later (an actuation delay).
  const size_t need =
      std::min(person_.size(), static_cast<size_t>(std::floor((t + kLookAheadS) / kDt)) + 2);
  while (closed_loop_->k < need) StepMotion(*closed_loop_, &command);
}

RobotCommand FollowCommand(const Scene& s, const Eigen::Vector3d& target_robot) {
  const double range = std::hypot(target_robot.x(), target_robot.y());
  const double bearing = std::atan2(target_robot.y(), target_robot.x());
  return {Clamp(s.follow_k_linear * (range - s.follow_distance_m), 0, s.follow_max_linear_mps),
          Clamp(s.follow_k_angular * bearing, -s.follow_max_angular_rps, s.follow_max_angular_rps)};
}

size_t World::Index(double t, double* frac) const {
  const double u = Clamp(t / kDt, 0, static_cast<double>(person_.size() - 2));
  const size_t i = static_cast<size_t>(u);
  *frac = u - i;
  return i;
}

PersonState World::Person(double t) const {
  double f;
  const size_t i = Index(t, &f);
  const PersonState &a = person_[i], &b = person_[i + 1];
  PersonState p = a;
  p.pod_world = (1 - f) * a.pod_world + f * b.pod_world;
  p.heading = a.heading + f * Wrap(b.heading - a.heading);
  p.speed = (1 - f) * a.speed + f * b.speed;
  p.gait_phase = (1 - f) * a.gait_phase + f * b.gait_phase;
  p.body_scale = (1 - f) * a.body_scale + f * b.body_scale;
  return p;
}

Pose2 World::Robot(double t) const {
  double f;
  const size_t i = Index(t, &f);
  const Pose2 &a = robot_[i], &b = robot_[i + 1];
  return {(1 - f) * a.x + f * b.x, (1 - f) * a.y + f * b.y, a.yaw + f * Wrap(b.yaw - a.yaw)};
}

Eigen::Vector3d World::PodInRobot(double t) const {
  return WorldToRobot(Robot(t), Person(t).pod_world);
}

double World::HeadingInRobot(double t) const { return Wrap(Person(t).heading - Robot(t).yaw); }

bool World::PanelAt(const Panel& p, double t, Eigen::Vector2d* a, Eigen::Vector2d* b) const {
  if (!p.moving) {
    *a = p.a;
    *b = p.b;
    return true;
  }
  if (t < p.t_begin || t > p.t_end) return false;
  const Pose2 r = Robot(t);
  const Eigen::Vector2d o(r.x, r.y);
  const Eigen::Vector2d target = Person(t).pod_world.head<2>();
  const Eigen::Vector2d n = Perp((target - o).normalized());
  const Eigen::Vector2d centre = o + p.ratio * (target - o) + p.slide_mps * (t - p.t_centre) * n;
  *a = centre - p.half_width * n;
  *b = centre + p.half_width * n;
  return true;
}

void World::PlaceWalls() {
  barriers_ = scene_.walls;
  for (const auto& w : scene_.walls) {
    Panel p;
    p.a = Eigen::Vector2d(w[0], w[1]);
    p.b = Eigen::Vector2d(w[2], w[3]);
    p.height = scene_.wall_height_m;
    p.kind = PanelKind::kWall;
    p.colour = scene_.outdoor ? Bgr{120, 130, 150} : Bgr{200, 205, 210};
    panels_.push_back(p);
  }
}

// Whether the walls keep the walk from the way from -> to: it crosses one, ends within 0.5 m of
// one, or brushes a free end. The one test for a waypoint drawn and a waypoint kept.
bool World::WalledOff(const Eigen::Vector2d& from, const Eigen::Vector2d& to) const {
  return CrossesWall(from, to, 0.5) || PassesWallEnd(from, to, 0.3);
}

// Whether the way from -> to passes within `margin` of a wall's free end on its way (nearest
// somewhere past `from`: a walk standing by an end may still leave it). The walk's steps keep
// 0.25 m from every wall, so a way that brushes an end is one the walk cannot take.
bool World::PassesWallEnd(const Eigen::Vector2d& from, const Eigen::Vector2d& to,
                          double margin) const {
  const Eigen::Vector2d d = to - from;
  const double dd = d.squaredNorm();
  if (dd < 1e-12) return false;
  for (const auto& w : barriers_) {
    for (const Eigen::Vector2d& e : {Eigen::Vector2d(w[0], w[1]), Eigen::Vector2d(w[2], w[3])}) {
      const double u = Clamp((e - from).dot(d) / dd, 0, 1);
      if (u > 0 && (from + u * d - e).norm() < margin) return true;
    }
  }
  return false;
}

// Whether the segment from -> to passes within `margin` of a wall, or ends that close to one.
bool World::CrossesWall(const Eigen::Vector2d& from, const Eigen::Vector2d& to,
                        double margin) const {
  for (const auto& w : barriers_) {
    const Eigen::Vector2d a(w[0], w[1]), b(w[2], w[3]);
    if (DistanceToSegment(to, a, b) < margin) return true;
    const Eigen::Vector2d d = to - from, e = b - a, f = a - from;
    const double den = d.x() * e.y() - d.y() * e.x();
    if (std::abs(den) < 1e-12) continue;
    const double t = (f.x() * e.y() - f.y() * e.x()) / den;
    const double u = (f.x() * d.y() - f.y() * d.x()) / den;
    if (t >= 0 && t <= 1 && u >= 0 && u <= 1) return true;
  }
  return false;
}

AcousticWorld World::AcousticsAt(double t) const {
  AcousticWorld w;
  const Scene& s = scene_;
  const double ground = GroundZ(s);
  w.floor_echo = s.floor_echo;
  w.floor_z = ground;
  const Pose2 robot = Robot(t);
  auto local = [&](const Eigen::Vector2d& p) -> Eigen::Vector2d {
    return WorldToRobot(robot, Eigen::Vector3d(p.x(), p.y(), 0)).head<2>();
  };
  for (const Figure& f : figures_) {
    if (t < f.t_begin || t > f.t_end) continue;
    const Eigen::Vector2d at = local(FigurePosition(f, t));
    if (f.wears_pod) {
      // Its pings that can arrive while a receiver listens: emitted within kMaxTofS of t.
      const long k0 = static_cast<long>(std::ceil((t - kMaxTofS - f.pod_phase_s) * f.pod_rate_hz));
      const long k1 = static_cast<long>(std::floor((t + kMaxTofS - f.pod_phase_s) * f.pod_rate_hz));
      for (long k = std::max(0L, k0); k <= k1; ++k) {
        ForeignPulse pulse;
        pulse.source = Eigen::Vector3d(at.x(), at.y(), ground + kPodHeightFraction * f.height);
        pulse.emitted_s = f.pod_phase_s + k / f.pod_rate_hz - t;
        w.foreign.push_back(pulse);
      }
    }
    AcousticBody b;
    b.centre = at;
    b.radius = s.body_radius_m;
    b.bottom = ground;
    b.top = ground + f.height;
    w.bodies.push_back(b);
  }
  for (const Panel& p : panels_) {
    AcousticPanel a;
    Eigen::Vector2d pa, pb;
    if (!PanelAt(p, t, &pa, &pb)) continue;
    a.a = local(pa);
    a.b = local(pb);
    a.bottom = ground + p.bottom;
    a.top = a.bottom + p.height;
    // Hard flat surfaces reflect; foliage, chairs and thin posts scatter.
    a.reflects = p.kind == PanelKind::kWall || p.kind == PanelKind::kCar ||
                 p.kind == PanelKind::kCabinet || p.kind == PanelKind::kCounter ||
                 p.kind == PanelKind::kPillar;
    w.panels.push_back(a);
  }
  return w;
}

void World::PlaceOcclusions(Rng& rng) {
  const Scene& s = scene_;
  if (s.occlusions_per_min <= 0) return;
  const double cam_h = s.sonar_height_m + s.camera_position[2];
  for (double t = 3.0 + rng.Exponential(s.occlusions_per_min / 60.0); t < duration_ - 1.0;
       t += rng.Exponential(s.occlusions_per_min / 60.0)) {
    OcclusionEvent ev;
    ev.duration = rng.Uniform(s.occlusion_duration_s[0], s.occlusion_duration_s[1]);
    ev.t_centre = t + ev.duration / 2;
    ev.partial = rng.Bernoulli(s.partial_occlusion_fraction);
    const Pose2 rc = Robot(ev.t_centre);
    const Eigen::Vector2d oc(rc.x, rc.y);
    const double range = (Person(ev.t_centre).pod_world.head<2>() - oc).norm();
    // Between the two, and never so close to the camera that it fills the view.
    constexpr double kMinOccluderDistanceM = 1.8;
    if (range < kMinOccluderDistanceM / 0.8) continue;
    Panel panel;
    panel.moving = true;
    panel.scripted_occluder = true;
    panel.ratio = std::clamp(rng.Uniform(0.55, 0.85), kMinOccluderDistanceM / range, 0.85);
    panel.half_width = 0.5 * rng.Uniform(1.0, 1.6);
    // Fully hidden while the target's silhouette, scaled to the occluder's depth, lies inside
    // the occluder: |slide| <= half_width - target half-width * ratio.
    const double target_half = 0.3 * panel.ratio;
    panel.slide_mps =
        (rng.Bernoulli(0.5) ? 1 : -1) * 2 * (panel.half_width - target_half) / ev.duration;
    panel.t_centre = ev.t_centre;
    // It enters and leaves well outside the view: 4 m of sliding on either side.
    const double travel = (panel.half_width + 4.0) / std::abs(panel.slide_mps);
    panel.t_begin = ev.t_centre - travel;
    panel.t_end = ev.t_centre + travel;
    // Height such that the sight line over the top meets the target at `cover` above ground.
    const double cover =
        ev.partial ? rng.Uniform(0.35, 0.65) * s.person_height_m : s.person_height_m + 0.25;
    panel.height = std::clamp(cam_h + panel.ratio * (cover - cam_h), 0.3, 3.0);
    if (s.outdoor) {
      panel.kind = PanelKind::kCar;  // a passing van, or a car for a partial occlusion
      panel.colour = RandomClothes(rng);
    } else {
      panel.kind = PanelKind::kCabinet;  // a trolley stacked with boxes
      panel.colour = ev.partial ? Bgr{60, 100, 140} : Bgr{70, 120, 165};
    }
    for (double& c : panel.colour) c = Clamp(c + rng.Normal(0, 15), 0, 255);
    panels_.push_back(panel);
    occlusions_.push_back(ev);
    t += ev.duration + 2.0;
  }
}

void World::PlaceDistractors(Rng& rng, Rng& crowd) {
  const Scene& s = scene_;
  if (s.distractors_per_min <= 0) return;
  for (double t = 1.0 + rng.Exponential(s.distractors_per_min / 60.0); t < duration_;
       t += rng.Exponential(s.distractors_per_min / 60.0)) {
    const Pose2 r = Robot(t);
    const Eigen::Vector2d o(r.x, r.y);
    const Eigen::Vector2d p = Person(t).pod_world.head<2>();
    const bool in_front = rng.Bernoulli(s.distractor_in_front);
    const double ratio = in_front ? rng.Uniform(0.45, 0.8) : rng.Uniform(1.2, 1.7);
    const Eigen::Vector2d cross = o + ratio * (p - o);
    const Eigen::Vector2d dir = (rng.Bernoulli(0.5) ? 1.0 : -1.0) * Perp((p - o).normalized());
    Figure f;
    const double speed = rng.Uniform(0.7, 1.4), half = 6.0;
    f.t_begin = t - half;
    f.t_end = t + half;
    f.velocity = speed * dir;
    f.start = cross - f.velocity * half;
    f.height = rng.Uniform(1.55, 1.9);
    f.dressed_like_target = rng.Bernoulli(s.distractor_same_clothes);
    if (f.dressed_like_target) {
      f.shirt = s.shirt;
      f.trousers = s.trousers;
      f.height = s.person_height_m + rng.Uniform(-0.08, 0.08);
    } else {
      f.shirt = RandomClothes(rng);
      f.trousers = RandomClothes(rng);
    }
    f.skin = s.skin;
    for (double& c : f.skin) c = Clamp(c + rng.Normal(0, 25), 0, 255);
    // Along the line of sight instead: toward or away from the robot, passing beside the
    // target's line at the same moment (drawn from their own stream, so that scenes without
    // them keep every other draw).
    if (s.distractor_along > 0 && crowd.Bernoulli(s.distractor_along)) {
      const Eigen::Vector2d line = (p - o).normalized();
      const double side = crowd.Uniform(0.4, 1.2) * (crowd.Bernoulli(0.5) ? 1 : -1);
      f.velocity = speed * (crowd.Bernoulli(0.5) ? 1.0 : -1.0) * line;
      f.start = cross + side * Perp(line) - f.velocity * half;
    }
    figures_.push_back(f);
    if (s.distractor_group_prob > 0 && crowd.Bernoulli(s.distractor_group_prob)) {
      const int companions = crowd.Bernoulli(0.5) ? 1 : 2;
      const Eigen::Vector2d abreast = Perp(f.velocity.normalized());
      for (int k = 1; k <= companions; ++k) {
        Figure g = f;
        g.start = f.start + (k % 2 ? 0.6 : -0.6) * ((k + 1) / 2) * abreast;
        g.height = crowd.Uniform(1.55, 1.9);
        g.dressed_like_target = false;
        g.shirt = RandomClothes(crowd);
        g.trousers = RandomClothes(crowd);
        figures_.push_back(g);
      }
    }
  }
}

void World::PlaceParked(Rng& rng) {
  const Scene& s = scene_;
  if (s.parked_occluders <= 0) return;
  // In view of the robot's start, across its line of sight, clear of where the robot and the
  // walker start; the walk (and the robot) keep out of them as of walls, so the walker passes
  // behind them.
  const double hfov = std::atan2(s.camera.width / 2.0, s.camera.fx);
  int placed = 0;
  int attempt = 0;
  for (; placed < s.parked_occluders && attempt < 50 * s.parked_occluders; ++attempt) {
    const double range = rng.Uniform(2.0, std::max(2.5, std::min(8.0, s.range_max_m - 0.5)));
    const double bearing = rng.Uniform(-hfov, hfov);
    const Eigen::Vector2d c = range * Dir(bearing);
    const Eigen::Vector2d across = Dir(bearing + M_PI / 2 + rng.Uniform(-0.35, 0.35));
    const double half = 0.5 * (s.outdoor ? rng.Uniform(3.5, 4.5) : rng.Uniform(1.0, 2.0));
    Panel panel;
    panel.a = c - half * across;
    panel.b = c + half * across;
    panel.kind = s.outdoor ? PanelKind::kCar : PanelKind::kCounter;
    panel.height = s.outdoor ? rng.Uniform(1.3, 1.6) : rng.Uniform(0.9, 1.3);
    panel.colour = s.outdoor ? RandomClothes(rng) : Bgr{80, 110, 140};
    auto distance = [&](const Eigen::Vector2d& q) {
      return DistanceToSegment(q, panel.a, panel.b);
    };
    // The walker starts 2.5-4 m out within 0.15 rad of straight ahead (SimulateMotion).
    bool clear = distance(Eigen::Vector2d::Zero()) > 1.5;
    for (double r0 = 2.4; clear && r0 <= 4.1; r0 += 0.1)
      for (double b0 = -0.16; clear && b0 <= 0.16; b0 += 0.04) clear = distance(r0 * Dir(b0)) > 0.8;
    for (const Panel& other : panels_)
      if (clear && other.kind != PanelKind::kWall)
        clear = distance(0.5 * (other.a + other.b)) > 1.0;
    if (!clear) continue;
    panels_.push_back(panel);
    barriers_.push_back({panel.a.x(), panel.a.y(), panel.b.x(), panel.b.y()});
    ++placed;
  }
}

void World::PlaceClutter(Rng& rng) {
  const Scene& s = scene_;
  int placed = 0;
  for (int attempt = 0; placed < s.clutter_props && attempt < 40 * s.clutter_props + 40;
       ++attempt) {
    const Eigen::Vector2d c(rng.Uniform(1.0, s.far_distance_m - 0.5),
                            rng.Uniform(-0.8, 0.8) * s.far_distance_m);
    // Keep clear of the paths: clutter is scenery, the scripted occluders hide the target.
    bool clear = true;
    for (size_t k = 0; clear && k < person_.size(); k += 25) {
      clear = (person_[k].pod_world.head<2>() - c).norm() > 1.0 &&
              (Eigen::Vector2d(robot_[k].x, robot_[k].y) - c).norm() > 2.5;
    }
    if (!clear) continue;
    Panel p;
    const double yaw = rng.Uniform(-M_PI, M_PI);
    double width;
    static const PanelKind kIndoor[] = {PanelKind::kPlant, PanelKind::kChair, PanelKind::kCabinet,
                                        PanelKind::kPillar};
    static const PanelKind kOutdoor[] = {PanelKind::kTree, PanelKind::kPost, PanelKind::kCar,
                                         PanelKind::kCounter};
    p.kind = s.outdoor ? kOutdoor[rng.Integer(0, 3)] : kIndoor[rng.Integer(0, 3)];
    switch (p.kind) {
      case PanelKind::kPlant:
        width = 0.5;
        p.height = rng.Uniform(0.8, 1.5);
        p.colour = {40, 120, 50};
        break;
      case PanelKind::kChair:
        width = 0.5;
        p.height = 0.9;
        p.colour = {30, 60, 110};
        break;
      case PanelKind::kCabinet:
        width = rng.Uniform(0.6, 1.4);
        p.height = rng.Uniform(1.0, 2.0);
        p.colour = {70, 110, 150};
        break;
      case PanelKind::kPillar:
        width = 0.4;
        p.height = 3.0;
        p.colour = {190, 190, 185};
        break;
      case PanelKind::kTree:
        width = rng.Uniform(1.2, 2.5);
        p.height = rng.Uniform(3, 6);
        p.colour = {40, 110, 60};
        break;
      case PanelKind::kPost:
        width = 0.15;
        p.height = 4.0;
        p.colour = {60, 60, 60};
        break;
      case PanelKind::kCar:
        width = 4.0;
        p.height = 1.45;
        p.colour = RandomClothes(rng);
        break;
      default:
        width = 1.0;
        p.height = 1.0;
        p.colour = {90, 120, 120};
        break;
    }
    for (double& v : p.colour) v = Clamp(v + rng.Normal(0, 15), 0, 255);
    p.a = c - 0.5 * width * Dir(yaw);
    p.b = c + 0.5 * width * Dir(yaw);
    panels_.push_back(p);
    ++placed;
  }
}

}  // namespace camsonar
