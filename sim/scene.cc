#include "sim/scene.h"

#include <cmath>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>
#include <opencv2/core.hpp>
#include <set>

#include "io/input_error.h"
#include "io/yaml_file.h"

namespace camsonar {
namespace {

class SceneReader {
 public:
  SceneReader(const std::string& path, const cv::FileNode& root, std::string text)
      : path_(path), root_(root), text_(std::move(text)) {}

  void Number(const char* section, const char* key, double lo, double hi, double* out) {
    const cv::FileNode n = Node(section, key);
    if (n.empty()) return;
    *out = Check(section, key, n, lo, hi);
  }
  void Integer(const char* section, const char* key, int lo, int hi, int* out) {
    double v = *out;
    Number(section, key, lo, hi, &v);
    if (v != std::floor(v)) Fail(section, key, "must be a whole number");
    *out = static_cast<int>(v);
  }
  template <size_t N>
  void Numbers(const char* section, const char* key, double lo, double hi,
               std::array<double, N>* out) {
    const cv::FileNode n = Node(section, key);
    if (n.empty()) return;
    if (!n.isSeq() || n.size() != N)
      Fail(section, key, "expected " + std::to_string(N) + " numbers");
    size_t i = 0;
    for (const cv::FileNode item : n) (*out)[i++] = Check(section, key, item, lo, hi);
  }
  // A flat list of numbers taken N at a time, at most `max_groups` groups.
  template <size_t N>
  void Groups(const char* section, const char* key, double lo, double hi, size_t max_groups,
              std::vector<std::array<double, N>>* out) {
    const cv::FileNode n = Node(section, key);
    if (n.empty()) return;
    if (!n.isSeq() || n.size() % N != 0 || n.size() > N * max_groups)
      Fail(section, key,
           "expected a list of numbers, " + std::to_string(N) + " per entry, at most " +
               std::to_string(max_groups) + " entries");
    out->assign(n.size() / N, {});
    size_t i = 0;
    for (const cv::FileNode item : n) {
      (*out)[i / N][i % N] = Check(section, key, item, lo, hi);
      ++i;
    }
  }
  void Flag(const char* section, const char* key, bool* out) {
    const cv::FileNode n = Node(section, key);
    if (n.empty()) return;
    if (!n.isInt() || (static_cast<int>(n) != 0 && static_cast<int>(n) != 1))
      Fail(section, key, "expected 0 or 1");
    *out = static_cast<int>(n) != 0;
  }
  std::string String(const char* key) {
    const cv::FileNode n = Node("", key);
    if (n.empty() || !n.isString()) Fail("", key, "missing or not a string");
    return static_cast<std::string>(n);
  }
  [[noreturn]] void Fail(const char* section, const char* key, const std::string& what) const {
    const std::string name = *section ? std::string(section) + "." + key : std::string(key);
    throw InputError(path_, YamlKeyLine(text_, key, section), "field '" + name + "': " + what);
  }
  // A field nothing asked for is a typo or a field of another version: refused, with its line.
  void RejectUnknown() const {
    for (const std::string& k : root_.keys()) {
      const auto it = taken_.find("");
      const bool top = it != taken_.end() && it->second.count(k);
      const auto sec = taken_.find(k);
      if (!top && sec == taken_.end()) Fail("", k.c_str(), "unknown field");
      if (sec == taken_.end()) continue;
      const cv::FileNode s = root_[k];
      if (!s.isMap()) {
        throw InputError(path_, YamlKeyLine(text_, k), "field '" + k + "': must be a mapping");
      }
      for (const std::string& f : s.keys())
        if (!sec->second.count(f)) Fail(k.c_str(), f.c_str(), "unknown field");
    }
  }

 private:
  cv::FileNode Node(const char* section, const char* key) {
    taken_[section].insert(key);
    if (*section) taken_[""];  // the section itself is known
    if (!*section) return root_[key];
    const cv::FileNode s = root_[section];
    if (s.empty()) return cv::FileNode();
    if (!s.isMap()) {
      throw InputError(path_, YamlKeyLine(text_, section),
                       std::string("field '") + section + "': must be a mapping");
    }
    return s[key];
  }
  double Check(const char* section, const char* key, const cv::FileNode& n, double lo, double hi) {
    const std::string name = *section ? std::string(section) + "." + key : std::string(key);
    try {
      return YamlNumber(n, path_, name, lo, hi);
    } catch (const InputError& e) {  // the same message, with the field's line
      const std::string what = e.what();
      const std::string prefix = path_ + ": ";
      throw InputError(path_, YamlKeyLine(text_, key, section),
                       what.rfind(prefix, 0) == 0 ? what.substr(prefix.size()) : what);
    }
  }
  std::string path_;
  cv::FileNode root_;
  std::string text_;
  std::map<std::string, std::set<std::string>> taken_;
};

}  // namespace

Scene LoadScene(const std::string& path) {
  cv::FileStorage storage = OpenYaml(path, "scene file");
  std::ifstream in(path, std::ios::binary);
  SceneReader r(
      path, storage.root(),
      std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>()));
  Scene s;
  s.name = r.String("name");
  r.Flag("", "outdoor", &s.outdoor);
  r.Number("", "far_distance_m", 5, 200, &s.far_distance_m);

  r.Number("robot", "sonar_height_m", 0.2, 2.0, &s.sonar_height_m);
  r.Numbers("robot", "camera_position", -1, 1, &s.camera_position);
  r.Number("robot", "camera_pitch_deg", -30, 30, &s.camera_pitch_deg);
  r.Number("robot", "follow_distance_m", 1.0, 7.0, &s.follow_distance_m);
  r.Number("robot", "follow_k_linear", 0, 10, &s.follow_k_linear);
  r.Number("robot", "follow_k_angular", 0, 10, &s.follow_k_angular);
  r.Number("robot", "follow_max_linear_mps", 0, 3, &s.follow_max_linear_mps);
  r.Number("robot", "follow_max_angular_rps", 0, 3, &s.follow_max_angular_rps);
  r.Number("robot", "search_after_s", 0, 60, &s.search_after_s);
  r.Number("robot", "search_rate_rps", 0, 3, &s.search_rate_rps);

  r.Integer("camera", "image_width", 64, 4096, &s.camera.width);
  r.Integer("camera", "image_height", 64, 4096, &s.camera.height);
  r.Number("camera", "fx", 10, 1e4, &s.camera.fx);
  r.Number("camera", "fy", 10, 1e4, &s.camera.fy);
  s.camera.cx = (s.camera.width - 1) / 2.0;
  s.camera.cy = (s.camera.height - 1) / 2.0;
  r.Number("camera", "cx", 0, s.camera.width, &s.camera.cx);
  r.Number("camera", "cy", 0, s.camera.height, &s.camera.cy);
  r.Number("camera", "rate_hz", 1, 200, &s.camera_rate_hz);
  r.Number("camera", "jitter_s", 0, 0.02, &s.camera_jitter_s);

  r.Numbers("sonar", "receivers_y", -2, 2, &s.receivers_y);
  for (int i = 1; i < kNumReceivers; ++i) {
    if (!(s.receivers_y[i] > s.receivers_y[i - 1])) {
      r.Fail("sonar", "receivers_y", "must increase");
    }
  }
  r.Number("sonar", "emitter_radius_m", 0, 0.3, &s.emitter_radius_m);
  r.Number("sonar", "temperature_c", -40, 60, &s.temperature_c);
  r.Number("sonar", "rate_hz", 0.5, 50, &s.sonar_rate_hz);
  r.Number("sonar", "stamp_jitter_s", 0, 0.05, &s.sonar_stamp_jitter_s);
  r.Number("sonar", "trigger_jitter_s", 0, 1e-3, &s.trigger_jitter_s);
  r.Number("sonar", "tof_noise_s", 0, 1e-3, &s.tof_noise_s);
  r.Number("sonar", "angle_delay_m_per_rad2", 0, 2, &s.angle_delay_m_per_rad2);
  r.Number("sonar", "beam_half_angle_deg", 5, 90, &s.beam_half_angle_deg);
  r.Number("sonar", "dropout_prob", 0, 1, &s.dropout_prob);
  r.Number("sonar", "multipath_prob", 0, 1, &s.multipath_prob);
  r.Numbers("sonar", "multipath_extra_m", 0, 20, &s.multipath_extra_m);
  r.Flag("sonar", "line_of_sight", &s.line_of_sight);
  r.Flag("sonar", "floor_echo", &s.floor_echo);
  r.Number("sonar", "body_radius_m", 0.05, 1.0, &s.body_radius_m);
  r.Number("sonar", "interference_prob", 0, 1, &s.interference_prob);
  r.Number("sonar", "interference_window_s", 1e-3, kMaxTofS, &s.interference_window_s);
  r.Number("sonar", "interferer_pods", 0, 1, &s.interferer_pods);
  r.Number("sonar", "air_jitter_per_m", 0, 0.1, &s.air_jitter_per_m);
  r.Flag("sonar_detection", "enabled", &s.threshold_detection);
  r.Number("sonar_detection", "carrier_hz", 1000, 1e6, &s.carrier_hz);
  r.Number("sonar_detection", "ring_up_s", 1e-6, 0.01, &s.ring_up_s);
  r.Number("sonar_detection", "snr_db_at_1m", 0, 150, &s.snr_db_at_1m);
  r.Number("sonar_detection", "threshold_db", 0, 60, &s.threshold_db);
  r.Number("sonar_detection", "beam_6db_half_angle_deg", 5, 180, &s.beam_6db_half_angle_deg);
  r.Number("sonar_detection", "absorption_db_per_m", 0, 20, &s.absorption_db_per_m);
  r.Number("sonar_detection", "reflection_loss_db", 0, 60, &s.reflection_loss_db);
  r.Integer("sonar_detection", "listen_cycles", 1, 10000, &s.listen_cycles);

  r.Number("person", "height_m", 1.0, 2.3, &s.person_height_m);
  r.Numbers("person", "skin_bgr", 0, 255, &s.skin);
  r.Numbers("person", "shirt_bgr", 0, 255, &s.shirt);
  r.Numbers("person", "trousers_bgr", 0, 255, &s.trousers);
  r.Number("person", "speed_min_mps", 0.05, 3, &s.speed_min_mps);
  r.Number("person", "speed_max_mps", s.speed_min_mps, 3, &s.speed_max_mps);
  r.Number("person", "range_min_m", 0.5, 20, &s.range_min_m);
  r.Number("person", "range_max_m", s.range_min_m + 0.5, 30, &s.range_max_m);
  r.Number("person", "max_bearing_deg", 0, 80, &s.max_bearing_deg);
  r.Number("person", "leave_view_prob", 0, 1, &s.leave_view_prob);
  r.Number("person", "crouch_per_min", 0, 30, &s.crouch_per_min);
  r.Number("person", "raise_per_min", 0, 30, &s.raise_per_min);
  r.Number("person", "stops_per_min", 0, 30, &s.stops_per_min);
  r.Numbers("person", "stop_duration_s", 0.1, 60, &s.stop_duration_s);
  r.Number("person", "sit_per_min", 0, 10, &s.sit_per_min);
  r.Numbers("person", "sit_duration_s", 0.5, 120, &s.sit_duration_s);
  r.Number("person", "runs_per_min", 0, 30, &s.runs_per_min);
  r.Number("person", "run_speed_mps", 0.5, 6, &s.run_speed_mps);
  r.Numbers("person", "run_duration_s", 0.1, 60, &s.run_duration_s);
  r.Number("person", "turn_rate_rps", 0.2, 10, &s.turn_rate_rps);
  for (const auto* d : {&s.stop_duration_s, &s.sit_duration_s, &s.run_duration_s}) {
    if ((*d)[1] < (*d)[0]) {
      const char* key = d == &s.stop_duration_s  ? "stop_duration_s"
                        : d == &s.sit_duration_s ? "sit_duration_s"
                                                 : "run_duration_s";
      r.Fail("person", key, "the second number must not be below the first");
    }
  }

  r.Number("hardness", "distractors_per_min", 0, 60, &s.distractors_per_min);
  r.Number("hardness", "distractor_same_clothes", 0, 1, &s.distractor_same_clothes);
  r.Number("hardness", "distractor_in_front", 0, 1, &s.distractor_in_front);
  r.Number("hardness", "distractor_along", 0, 1, &s.distractor_along);
  r.Number("hardness", "distractor_group_prob", 0, 1, &s.distractor_group_prob);
  r.Integer("hardness", "parked_occluders", 0, 100, &s.parked_occluders);
  r.Number("hardness", "shake_pitch_deg", 0, 10, &s.shake_pitch_deg);
  r.Number("hardness", "shake_roll_deg", 0, 10, &s.shake_roll_deg);
  r.Number("hardness", "shake_hz", 0.1, 30, &s.shake_hz);
  r.Number("hardness", "occlusions_per_min", 0, 30, &s.occlusions_per_min);
  r.Numbers("hardness", "occlusion_duration_s", 0.1, 10, &s.occlusion_duration_s);
  r.Number("hardness", "partial_occlusion_fraction", 0, 1, &s.partial_occlusion_fraction);
  r.Integer("hardness", "clutter_props", 0, 500, &s.clutter_props);
  r.Number("hardness", "light_variation", 0, 0.9, &s.light_variation);
  r.Number("hardness", "light_period_s", 1, 1000, &s.light_period_s);
  r.Number("hardness", "light_events_per_min", 0, 30, &s.light_events_per_min);
  r.Number("hardness", "noise_sigma", 0, 50, &s.noise_sigma);
  r.Number("hardness", "blur_exposure_s", 0, 0.1, &s.blur_exposure_s);
  r.Number("shadows", "darkness", 0, 0.9, &s.shadow_darkness);
  r.Number("shadows", "length_m", 0, 5, &s.shadow_length_m);
  r.Number("shadows", "sun_bearing_deg", -180, 180, &s.sun_bearing_deg);
  r.Groups("shadows", "shade_patches", -1000, 1000, 64, &s.shade_patches);
  for (const auto& p : s.shade_patches) {
    if (!(p[2] > p[0] && p[3] > p[1]))
      r.Fail("shadows", "shade_patches", "each patch is [x0, y0, x1, y1] with x1 > x0 and y1 > y0");
  }
  r.Number("shadows", "shade_gain", 0.1, 1, &s.shade_gain);
  r.Number("texture", "clothing", 0, 0.9, &s.texture_clothing);
  r.Number("texture", "background", 0, 0.9, &s.texture_background);
  r.Number("texture", "scale_m", 0.005, 1, &s.texture_scale_m);
  r.Flag("camera_sensor", "enabled", &s.sensor_model);
  r.Number("camera_sensor", "base_light", 0.05, 4, &s.base_light);
  r.Number("camera_sensor", "auto_exposure_lag_s", 0, 10, &s.auto_exposure_lag_s);
  r.Number("camera_sensor", "max_gain", 1, 64, &s.max_gain);
  r.Number("camera_sensor", "read_noise", 0, 50, &s.read_noise);
  r.Number("camera_sensor", "shot_noise", 0, 50, &s.shot_noise);
  r.Integer("camera_sensor", "jpeg_quality", 10, 100, &s.jpeg_quality);

  r.Number("measurements", "camera_sigma_px", 0.01, 100, &s.measurement_camera_sigma_px);
  r.Number("measurements", "sonar_sigma_m", 1e-4, 5, &s.measurement_sonar_sigma_m);
  r.Number("measurements", "random_walk_q", 0, 100, &s.random_walk_q);
  r.Number("measurements", "constant_velocity_q", 0, 100, &s.constant_velocity_q);
  r.Number("measurements", "camera_latency_s", 0, 5, &s.camera_latency_s);
  r.Number("measurements", "sonar_latency_s", 0, 5, &s.sonar_latency_s);

  r.Groups("", "walls", -1000, 1000, 64, &s.walls);
  for (const auto& w : s.walls) {
    if (std::hypot(w[2] - w[0], w[3] - w[1]) < 0.1)
      r.Fail("", "walls", "a wall is shorter than 0.1 m");
  }
  r.Number("", "wall_height_m", 0.5, 20, &s.wall_height_m);
  r.RejectUnknown();
  return s;
}

RunConfig RunConfigForScene(const Scene& s, const Eigen::Vector3d& initial_position) {
  RunConfig c;
  c.camera = s.camera;
  SetForwardLookingExtrinsics(
      Eigen::Vector3d(s.camera_position[0], s.camera_position[1], s.camera_position[2]),
      s.camera_pitch_deg * M_PI / 180.0, 0.0, &c.camera);
  c.camera_rate_hz = s.camera_rate_hz;
  for (int i = 0; i < kNumReceivers; ++i)
    c.sonar.receivers[i] = Eigen::Vector3d(0, s.receivers_y[i], 0);
  for (int j = 0; j < kNumEmitters; ++j) {
    const double a = 2.0 * M_PI * j / kNumEmitters;
    c.sonar.emitter_offsets[j] =
        Eigen::Vector3d(s.emitter_radius_m * std::cos(a), s.emitter_radius_m * std::sin(a), 0);
  }
  c.sonar.speed_of_sound_mps = SpeedOfSoundFromTemperature(s.temperature_c);
  c.sonar_rate_hz = s.sonar_rate_hz;
  c.sonar_height_above_floor_m = s.sonar_height_m;
  c.person_height_m = s.person_height_m;
  c.initial_position = initial_position;
  return c;
}

}  // namespace camsonar
