// A simulated scene (data/scenes/*.yaml, documented in docs/scenes.md): the robot and its
// sensors, the person and how they walk, and what makes tracking hard (distractors, occluders,
// clutter, lighting, noise, blur, sonar delay and multipath).
#pragma once

#include <array>
#include <string>
#include <vector>

#include "io/run.h"

namespace camsonar {

using Bgr = std::array<double, 3>;

struct Scene {
  std::string name;
  bool outdoor = false;
  double far_distance_m = 12.0;  // distance of the far layer (walls, buildings)

  // Robot and sensors.
  double sonar_height_m = 0.85;                           // receiver line above the ground
  std::array<double, 3> camera_position{0.0, 0.0, 0.12};  // robot frame
  double camera_pitch_deg = 4.0;
  CameraModel camera;  // intrinsics only; extrinsics follow from position and pitch
  double camera_rate_hz = 25.0;
  double camera_jitter_s = 0.003;
  std::array<double, kNumReceivers> receivers_y{-0.3, -0.1, 0.1, 0.3};
  double emitter_radius_m = 0.06;  // 3 emitters at 120 degrees around the pod
  double temperature_c = 20.0;
  double sonar_rate_hz = 5.0;
  double sonar_stamp_jitter_s = 0.002;
  double trigger_jitter_s = 2e-5;        // RF trigger latency, common to the 4 receivers
  double tof_noise_s = 3e-5;             // per-receiver timing noise
  double angle_delay_m_per_rad2 = 0.12;  // systematic extra path off the receiver's axis
  double beam_half_angle_deg = 60.0;     // no echo outside
  double dropout_prob = 0.02;
  double multipath_prob = 0.05;
  std::array<double, 2> multipath_extra_m{0.3, 2.5};
  // The geometry of sound (sim/acoustics.h): paths blocked by people and panels, echoes off
  // the floor and off reflecting panels (walls, vans, cabinets) when the direct path is blocked.
  bool line_of_sight = true;
  bool floor_echo = true;
  double body_radius_m = 0.2;  // other people, as cylinders, for the sound
  // Other ultrasonic sources: per receiver and reading, the chance that a foreign pulse arrives
  // first (uniform over interference_window_s after the trigger).
  double interference_prob = 0.0;
  double interference_window_s = 0.03;
  // Other pods: this fraction of the passers-by wear a pod like the target's, pinging on their
  // own clock at the sonar's rate give or take 3% (so their pulses drift through ours and
  // interfere in episodes, as two unsynchronised pods do); a receiver reports a foreign pulse
  // that reaches it, inside its beam, before the target's own. The direct path only.
  double interferer_pods = 0.0;
  // Air currents: extra path noise, its standard deviation per metre travelled.
  double air_jitter_per_m = 0.0;
  // How a receiver times an arrival (the sonar_detection section; off unless given, when an
  // arrival is timed exactly). A narrow-band transducer pair rings up slowly: the envelope of
  // each emitter's burst grows as 1 - exp(-t / ring_up_s) from its arrival; its amplitude, in
  // units of the receiver's noise, is snr_db_at_1m on both transducers' axes at 1 m, less
  // spherical spreading, air absorption (absorption_db_per_m), each transducer's directivity
  // (a Gaussian beam in dB, -6 dB at beam_6db_half_angle_deg off its axis; each emitter faces
  // out from the pod) and reflection_loss_db per bounce. The three emitters' envelopes add in
  // power. The receiver reports the first carrier peak (carrier_hz) at which envelope plus
  // noise (one Gaussian draw per peak) crosses threshold_db; none within listen_cycles of the
  // first arrival: a missing echo. So a weak arrival -- far, off the beam, from an emitter
  // facing away -- is timed late and jitters by whole carrier cycles.
  bool threshold_detection = false;
  double carrier_hz = 40000;
  double ring_up_s = 2.4e-4;
  double snr_db_at_1m = 50;
  double threshold_db = 14;
  double beam_6db_half_angle_deg = 40;
  double absorption_db_per_m = 1.3;
  double reflection_loss_db = 3;
  int listen_cycles = 48;

  // Walls (world frame, full height wall_height_m): reflect sound, block sound and view, and
  // keep the person's walk on their side. Each is [x0, y0, x1, y1].
  std::vector<std::array<double, 4>> walls;
  double wall_height_m = 2.6;

  // Robot following (--robot=follow): the paper's proportional controller.
  double follow_distance_m = 3.0;
  double follow_k_linear = 0.8;
  double follow_k_angular = 1.5;
  double follow_max_linear_mps = 1.2;
  double follow_max_angular_rps = 0.9;
  // Steering on its own estimate, lost for longer than search_after_s: turn in place at
  // search_rate_rps toward the side the person was last seen on (0: stand still).
  double search_after_s = 2.0;
  double search_rate_rps = 0.6;

  // The person.
  double person_height_m = 1.75;
  Bgr skin{120, 150, 200};
  Bgr shirt{40, 40, 170};
  Bgr trousers{90, 60, 40};
  double speed_min_mps = 0.3;
  double speed_max_mps = 1.5;
  double range_min_m = 1.5;
  double range_max_m = 8.0;
  double max_bearing_deg = 25.0;
  double leave_view_prob = 0.12;  // chance a waypoint lies outside the camera's view
  double crouch_per_min = 1.5;
  double raise_per_min = 1.0;
  // How the walk varies (0: never; the plain scenes): stops (standing still for
  // stop_duration_s), sitting (the pod 0.45-0.55 m lower for sit_duration_s, not walking),
  // running (run_speed_mps for run_duration_s), and the sharpest turn the walker makes.
  double stops_per_min = 0;
  std::array<double, 2> stop_duration_s{2.0, 6.0};
  double sit_per_min = 0;
  std::array<double, 2> sit_duration_s{8.0, 20.0};
  double runs_per_min = 0;
  double run_speed_mps = 3.0;
  std::array<double, 2> run_duration_s{2.0, 5.0};
  double turn_rate_rps = 1.2;

  // What makes it hard.
  double distractors_per_min = 8.0;
  double distractor_same_clothes = 0.3;
  double distractor_in_front = 0.5;
  // Passers-by along the line of sight (toward or away from the robot, beside the target)
  // rather than across it, and in groups of 2-3 walking abreast.
  double distractor_along = 0;
  double distractor_group_prob = 0;
  // Parked cars (outdoor) or counters (indoor) standing across the view from the robot's start;
  // the walk keeps out of them, so the walker passes behind them. 0 in the plain scenes.
  int parked_occluders = 0;
  double occlusions_per_min = 3.0;
  std::array<double, 2> occlusion_duration_s{0.5, 3.0};
  double partial_occlusion_fraction = 0.4;
  int clutter_props = 30;
  double light_variation = 0.25;
  double light_period_s = 20.0;
  double light_events_per_min = 1.0;  // sudden changes (lights switched, clouds)
  double noise_sigma = 4.0;           // grey levels
  double blur_exposure_s = 0.015;     // motion blur length = image speed x exposure
  // Uneven floor: the camera shakes in pitch and roll (standard deviations, degrees) with
  // motion up to shake_hz; what the extrinsics in run.yaml do not know.
  double shake_pitch_deg = 0, shake_roll_deg = 0, shake_hz = 3.0;

  // Shadows (the shadows section; off unless given). Each person casts a soft shadow on the
  // floor, shadow_darkness its depth (0: none), shadow_length_m how far it falls towards
  // sun_bearing_deg (world frame; 0 m: a contact shadow under the feet). Shade patches, world
  // rectangles [x0, y0, x1, y1, ...] (a building's or a tree's shade outdoors, the dark between
  // ceiling lights indoors): the floor inside and a person standing inside are drawn at
  // shade_gain of their light.
  double shadow_darkness = 0, shadow_length_m = 0.4, sun_bearing_deg = 30;
  std::vector<std::array<double, 4>> shade_patches;
  double shade_gain = 0.55;

  // Texture (the texture section; off unless given): value noise of cells texture_scale_m
  // across on every person's clothes, skin and hair (fixed to the body, so it moves with it,
  // amplitude texture_clothing: the light within 1 +- it) and on the floor and the far walls
  // (texture_background).
  double texture_clothing = 0, texture_background = 0, texture_scale_m = 0.05;

  // The camera as a sensor (the camera_sensor section; off unless given): light reaching it is
  // base_light x the variation above; auto-exposure gain follows 1 / light with a first-order
  // lag (auto_exposure_lag_s), within [1, max_gain], so a dimmer scene comes out as bright but
  // noisier; noise, before the gain, is read noise plus shot noise growing with the signal
  // (shot_noise grey levels at full scale). Replaces noise_sigma and the plain light gain.
  bool sensor_model = false;
  double base_light = 1.0;
  double auto_exposure_lag_s = 0.5;
  double max_gain = 8.0;
  double read_noise = 2.0;
  double shot_noise = 4.0;
  int jpeg_quality = 90;  // frames.avi's MJPG quality: the codec's artifacts

  // --measurements_only.
  double measurement_camera_sigma_px = 3.0;
  double measurement_sonar_sigma_m = 0.05;
  double random_walk_q = 0.25;        // m^2/s per axis
  double constant_velocity_q = 0.01;  // m^2/s^3 per axis (white-noise acceleration)
  double camera_latency_s = 0.0;
  double sonar_latency_s = 0.0;
};

// Reads a scene file. Every field but `name` is optional (defaults above); a field of the wrong
// type or out of range is an InputError naming it.
Scene LoadScene(const std::string& path);

// The run.yaml configuration a scene implies (camera extrinsics, array geometry, ...).
RunConfig RunConfigForScene(const Scene& scene, const Eigen::Vector3d& initial_position);

// Ground height in the robot frame (the receiver line is z = 0).
inline double GroundZ(const Scene& s) { return -s.sonar_height_m; }

}  // namespace camsonar
