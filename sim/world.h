// The simulated world over time: the target's walk, the robot's motion (static, or following with
// the paper's proportional controller), distractor people and static panels (occluders, clutter).
// The world frame is the robot's pose at t = 0; heights are robot-frame z (receiver line at 0).
#pragma once

#include <Eigen/Core>
#include <Eigen/LU>
#include <array>
#include <cstdint>
#include <memory>
#include <vector>

#include "sim/acoustics.h"
#include "sim/random.h"
#include "sim/scene.h"

namespace camsonar {

struct Pose2 {
  double x = 0, y = 0, yaw = 0;
};

struct PersonState {
  Eigen::Vector3d pod_world;  // pod: world x, y; robot-frame height z
  double heading = 0;         // walking direction, world frame
  double speed = 0;
  double gait_phase = 0;  // radians, advances one cycle per stride
  double body_scale = 1;  // < 1 while crouching
};

// A walking person who is not the target.
struct Figure {
  double t_begin = 0, t_end = 0;
  Eigen::Vector2d start = Eigen::Vector2d::Zero();  // position at t_begin, world
  Eigen::Vector2d velocity = Eigen::Vector2d::Zero();
  double height = 1.7;
  Bgr skin, shirt, trousers;
  bool dressed_like_target = false;
  // A pod of its own (Scene::interferer_pods): its ping rate and the time of its first ping.
  bool wears_pod = false;
  double pod_rate_hz = 0, pod_phase_s = 0;
};

enum class PanelKind { kPillar, kCabinet, kCounter, kPlant, kChair, kTree, kCar, kPost, kWall };

// A vertical rectangle standing on the ground, from a to b (world), `height` tall.
struct Panel {
  Eigen::Vector2d a = Eigen::Vector2d::Zero(), b = Eigen::Vector2d::Zero();
  double bottom = 0;  // above the ground
  double height = 1;
  PanelKind kind = PanelKind::kPillar;
  Bgr colour{128, 128, 128};
  // A scripted occluder (a trolley, a van) moves: it exists from t_begin to t_end, and at time t
  // stands at `ratio` of the way from the robot to the target, slid sideways across the line of
  // sight by slide_mps * (t - t_centre), so that it hides the target for a chosen duration.
  bool scripted_occluder = false;
  bool moving = false;
  double t_begin = 0, t_end = 0, t_centre = 0, ratio = 0.8, slide_mps = 0, half_width = 0.5;
};

struct OcclusionEvent {
  double t_centre = 0, duration = 0;
  bool partial = false;
};

// What the robot is told to do: forward speed (m/s) and turn rate (rad/s).
struct RobotCommand {
  double v = 0, w = 0;
};

// The paper's proportional following controller toward a robot-frame position, with the
// scene's gains, distance and limits.
RobotCommand FollowCommand(const Scene& scene, const Eigen::Vector3d& target_robot);

class World {
 public:
  // The whole run is planned at construction, the robot (when following) steered on the true
  // position; the occluders and passers-by are placed on that plan.
  World(const Scene& scene, double duration_s, uint64_t seed, bool follow_robot);
  ~World();
  World(const World&) = delete;
  World& operator=(const World&) = delete;

  // The closed loop: the walk and the robot's motion simulated again from the start, the robot
  // now driven by AdvanceTo's commands (what the robot's own estimate makes it do). Person(t)
  // and Robot(t) then hold up to the time last advanced to; the scripted occluders keep to the
  // line between the robot and the person wherever the robot goes.
  void StartClosedLoop();
  void AdvanceTo(double t, const RobotCommand& command);
  // How far past t the world is known after AdvanceTo(t): what the renderer reads for blur.
  static constexpr double kLookAheadS = 0.02;

  PersonState Person(double t) const;
  Pose2 Robot(double t) const;
  // Pod position and walking heading in the robot frame at time t.
  Eigen::Vector3d PodInRobot(double t) const;
  double HeadingInRobot(double t) const;
  // Ground endpoints of a panel at time t; false while a moving panel does not exist.
  bool PanelAt(const Panel& p, double t, Eigen::Vector2d* a, Eigen::Vector2d* b) const;
  Eigen::Vector2d FigurePosition(const Figure& f, double t) const {
    return f.start + f.velocity * (t - f.t_begin);
  }

  // What the sound meets at time t, in the robot frame: the other people, every panel (the
  // scene's walls, the scripted occluders and the clutter) and the floor.
  AcousticWorld AcousticsAt(double t) const;

  const std::vector<Figure>& figures() const { return figures_; }
  const std::vector<Panel>& panels() const { return panels_; }
  const std::vector<OcclusionEvent>& occlusion_events() const { return occlusions_; }
  double duration() const { return duration_; }

 private:
  struct Motion;
  Motion StartMotion(Rng& rng);
  void StepMotion(Motion& m, const RobotCommand* command);
  Eigen::Vector2d NewWaypoint(Motion& m, bool any_bearing) const;
  Eigen::Vector2d ReachableWaypoint(Motion& m) const;
  void SimulateMotion(Rng& rng);
  void ScheduleHeight(Rng& rng);
  void PlaceOcclusions(Rng& rng);
  void PlaceDistractors(Rng& rng, Rng& crowd);
  void PlaceClutter(Rng& rng);
  void PlaceWalls();
  void PlaceParked(Rng& rng);
  bool CrossesWall(const Eigen::Vector2d& from, const Eigen::Vector2d& to, double margin) const;
  bool PassesWallEnd(const Eigen::Vector2d& from, const Eigen::Vector2d& to, double margin) const;
  bool WalledOff(const Eigen::Vector2d& from, const Eigen::Vector2d& to) const;
  size_t Index(double t, double* frac) const;

  const Scene& scene_;
  double duration_;
  bool follow_;
  uint64_t seed_;
  std::unique_ptr<Motion> closed_loop_;
  // What the walker and the robot do not pass through: the walls and the parked occluders.
  std::vector<std::array<double, 4>> barriers_;
  static constexpr double kDt = 0.01;
  // How near a person cornered by the robot walks past it: at arm's length, body to body.
  static constexpr double kPassRobotM = 0.8;
  std::vector<PersonState> person_;  // every kDt
  std::vector<Pose2> robot_;
  struct HeightEvent {
    double t0, duration, amplitude;
    bool hold = false;  // down in 1 s, held, up in 1 s (sitting); else a smooth bump
  };
  std::vector<HeightEvent> height_events_;
  // Stops, sits and runs: while one lasts the walker wants `speed` (0 for a stop or a sit).
  struct GaitEvent {
    double t0, duration, speed;
  };
  std::vector<GaitEvent> gait_events_;
  void ScheduleGait(Rng& rng);
  double height_phase_ = 0;
  std::vector<Figure> figures_;
  std::vector<Panel> panels_;
  std::vector<OcclusionEvent> occlusions_;
};

// Robot-frame coordinates of a world point at the given robot pose (z passes through).
Eigen::Vector3d WorldToRobot(const Pose2& robot, const Eigen::Vector3d& p_world);

}  // namespace camsonar
