#include "io/run_summary.h"

#include <algorithm>
#include <cmath>
#include <sstream>

namespace camsonar {
namespace {

StreamStats Stats(const std::vector<double>& t, double nominal_hz) {
  StreamStats s;
  s.count = static_cast<int>(t.size());
  if (t.empty()) return s;
  s.first_t = t.front();
  s.last_t = t.back();
  if (t.size() < 2) return s;
  std::vector<double> dt;
  for (size_t i = 1; i < t.size(); ++i) dt.push_back(t[i] - t[i - 1]);
  s.max_dt_s = *std::max_element(dt.begin(), dt.end());
  for (double d : dt) s.gaps += nominal_hz > 0 && d > 1.5 / nominal_hz;
  std::nth_element(dt.begin(), dt.begin() + dt.size() / 2, dt.end());
  s.median_dt_s = dt[dt.size() / 2];
  s.mean_rate_hz = (t.size() - 1) / (t.back() - t.front());
  return s;
}

std::string Line(const char* name, const StreamStats& s, double nominal) {
  char buf[256];
  if (s.count == 0) {
    std::snprintf(buf, sizeof buf, "  %-20s none\n", name);
  } else {
    std::snprintf(buf, sizeof buf,
                  "  %-20s %7d  %.2f-%.2f s  %.2f Hz (nominal %.1f)  median dt %.4f s  max dt %.3f "
                  "s  gaps %d\n",
                  name, s.count, s.first_t, s.last_t, s.mean_rate_hz, nominal, s.median_dt_s,
                  s.max_dt_s, s.gaps);
  }
  return buf;
}

}  // namespace

RunSummary SummariseRun(const Run& run) {
  RunSummary s;
  std::vector<double> ft, st, cmt, smt;
  for (const auto& f : run.frames) ft.push_back(f.t);
  for (const auto& r : run.sonar) {
    st.push_back(r.t);
    int echoes = 0;
    for (int i = 0; i < kNumReceivers; ++i) {
      if (std::isnan(r.tof_s[i]))
        ++s.missing_echoes[i];
      else
        ++echoes;
    }
    s.sonar_unusable += echoes < 2;
  }
  double latest_t = -1e300;
  for (const auto& m : run.measurements) {
    (m.sensor == Sensor::kCamera ? cmt : smt).push_back(m.t);
    s.late_measurements += m.t < latest_t;
    latest_t = std::max(latest_t, m.t);
    s.max_latency_s = std::max(s.max_latency_s, m.arrival_t - m.t);
  }
  std::sort(cmt.begin(), cmt.end());
  std::sort(smt.begin(), smt.end());
  s.frames = Stats(ft, run.config.camera_rate_hz);
  s.sonar = Stats(st, run.config.sonar_rate_hz);
  s.camera_measurements = Stats(cmt, run.config.camera_rate_hz);
  s.sonar_measurements = Stats(smt, run.config.sonar_rate_hz);
  double t0 = 1e300, t1 = -1e300;
  for (const StreamStats* x :
       {&s.frames, &s.sonar, &s.camera_measurements, &s.sonar_measurements}) {
    if (x->count == 0) continue;
    t0 = std::min(t0, x->first_t);
    t1 = std::max(t1, x->last_t);
  }
  s.duration_s = t1 > t0 ? t1 - t0 : 0;

  if (run.has_truth && !run.truth.empty()) {
    // Truth at frame times, where the camera's view of the person is defined.
    std::vector<const TruthSample*> at;
    size_t j = 0;
    for (const auto& f : run.frames) {
      while (j < run.truth.size() && run.truth[j].t < f.t - 1e-9) ++j;
      if (j < run.truth.size() && std::abs(run.truth[j].t - f.t) < 1e-6)
        at.push_back(&run.truth[j]);
    }
    if (run.frames.empty())
      for (const auto& x : run.truth) at.push_back(&x);
    s.truth_samples = static_cast<int>(at.size());
    std::vector<double> episodes;
    double start = -1;
    const int W = run.config.camera.width, H = run.config.camera.height;
    for (const TruthSample* x : at) {
      const bool in_view =
          std::isfinite(x->box.u) && x->box.u >= 0 && x->box.u < W && x->box.v >= 0 && x->box.v < H;
      if (!in_view) ++s.out_of_view;
      const bool hidden = in_view && x->visible < 0.05;
      if (hidden) ++s.hidden;
      if (in_view && x->visible >= 0.05 && x->visible < 0.7) ++s.partial;
      if (hidden && start < 0) start = x->t;
      if (!hidden && start >= 0) {
        episodes.push_back(x->t - start);
        start = -1;
      }
    }
    if (!episodes.empty()) {
      std::sort(episodes.begin(), episodes.end());
      s.occlusion_episodes = static_cast<int>(episodes.size());
      s.occlusion_min_s = episodes.front();
      s.occlusion_max_s = episodes.back();
      s.occlusion_median_s = episodes[episodes.size() / 2];
    }
    s.range_min_m = 1e9;
    s.z_min_m = 1e9;
    s.range_max_m = s.z_max_m = -1e9;
    for (size_t i = 0; i < run.truth.size(); ++i) {
      const Eigen::Vector3d& p = run.truth[i].position;
      s.range_min_m = std::min(s.range_min_m, p.head<2>().norm());
      s.range_max_m = std::max(s.range_max_m, p.head<2>().norm());
      s.z_min_m = std::min(s.z_min_m, p.z());
      s.z_max_m = std::max(s.z_max_m, p.z());
    }
  }
  return s;
}

std::string FormatRunSummary(const Run& run, const RunSummary& s) {
  std::ostringstream o;
  char buf[512];
  o << "run " << run.dir << "\n";
  if (!run.config.description.empty()) o << "  " << run.config.description << "\n";
  const CameraModel& c = run.config.camera;
  std::snprintf(buf, sizeof buf,
                "  camera %dx%d f=(%.1f, %.1f) c=(%.1f, %.1f); sonar c=%.1f m/s; person %.2f m\n",
                c.width, c.height, c.fx, c.fy, c.cx, c.cy, run.config.sonar.speed_of_sound_mps,
                run.config.person_height_m);
  o << buf;
  std::snprintf(buf, sizeof buf, "  duration %.2f s\n", s.duration_s);
  o << buf;
  o << Line("frames", s.frames, run.config.camera_rate_hz);
  o << Line("sonar readings", s.sonar, run.config.sonar_rate_hz);
  if (s.sonar.count > 0) {
    o << "  missing echoes      ";
    for (int i = 0; i < kNumReceivers; ++i) {
      std::snprintf(buf, sizeof buf, " r%d %d (%.1f%%)", i + 1, s.missing_echoes[i],
                    100.0 * s.missing_echoes[i] / s.sonar.count);
      o << buf;
    }
    std::snprintf(buf, sizeof buf, "; %d readings with < 2 echoes\n", s.sonar_unusable);
    o << buf;
  }
  if (run.has_measurements) {
    o << Line("camera measurements", s.camera_measurements, run.config.camera_rate_hz);
    o << Line("sonar measurements", s.sonar_measurements, run.config.sonar_rate_hz);
    std::snprintf(buf, sizeof buf, "  out-of-order arrivals %d, max latency %.3f s\n",
                  s.late_measurements, s.max_latency_s);
    o << buf;
  }
  if (!run.has_truth) {
    o << "  truth: absent\n";
  } else {
    std::snprintf(buf, sizeof buf,
                  "  truth: %zu samples; range %.2f-%.2f m, z %.2f-%.2f m\n"
                  "  at frames: %d hidden, %d partly occluded, %d out of view (of %d)\n"
                  "  full occlusions: %d, lasting %.2f / %.2f / %.2f s (min / median / max)\n",
                  run.truth.size(), s.range_min_m, s.range_max_m, s.z_min_m, s.z_max_m, s.hidden,
                  s.partial, s.out_of_view, s.truth_samples, s.occlusion_episodes,
                  s.occlusion_min_s, s.occlusion_median_s, s.occlusion_max_s);
    o << buf;
  }
  return o.str();
}

}  // namespace camsonar
