#include "sim/sonar_sim.h"

#include <cmath>
#include <optional>

namespace camsonar {

double AngleDependentDelayM(const Scene& scene, double angle_rad) {
  return scene.angle_delay_m_per_rad2 * angle_rad * angle_rad;
}

SonarReading SimulateSonarReading(const Scene& scene, const SonarArray& array, double t,
                                  const Eigen::Vector3d& pod_robot, double heading_robot, Rng& rng,
                                  const SonarSurroundings& surroundings) {
  SonarReading out;
  out.t = t;
  const auto emitters = EmitterPositions(array, pod_robot, heading_robot);
  const double trigger = rng.Normal(0, scene.trigger_jitter_s);
  const double half_beam = scene.beam_half_angle_deg * M_PI / 180.0;
  for (int i = 0; i < kNumReceivers; ++i) {
    const Eigen::Vector3d& r = array.receivers[i];
    double first = 1e9;
    for (const auto& e : emitters) first = std::min(first, (e - r).norm());
    const Eigen::Vector3d d = pod_robot - r;
    const double angle = std::atan2(d.y(), d.x());
    // Draw every random number whatever the outcome, so one dropout does not reshuffle the rest.
    const double u_drop = rng.Uniform(), u_mp = rng.Uniform(), extra = rng.Uniform();
    const double noise = rng.Normal(0, scene.tof_noise_s);
    // Interference and air currents draw from their own generator, every time.
    double u_int = 1, t_int = 0, air = 0;
    if (surroundings.rng) {
      u_int = surroundings.rng->Uniform();
      t_int = surroundings.rng->Uniform(0, scene.interference_window_s);
      air = surroundings.rng->Normal(0, 1);
    }
    // Another pod's pulse heard first, if one reaches this receiver inside its beam.
    double foreign = std::nan("");
    if (surroundings.world) {
      for (const ForeignPulse& f : surroundings.world->foreign) {
        const Eigen::Vector3d fd = f.source - r;
        if (fd.x() <= 0 || std::abs(std::atan2(fd.y(), fd.x())) > half_beam) continue;
        const double arrival = f.emitted_s + fd.norm() / array.speed_of_sound_mps;
        if (arrival > 0 && arrival <= kMaxTofS && !(arrival >= foreign)) foreign = arrival;
      }
    }
    auto or_foreign = [&](double tof) { return foreign < tof || std::isnan(tof) ? foreign : tof; };
    double path;
    if (surroundings.world && scene.line_of_sight) {
      const std::optional<Arrival> a =
          FirstArrival(*surroundings.world, pod_robot, emitters, r, half_beam);
      if (!a || u_drop < scene.dropout_prob) {
        out.tof_s[i] = or_foreign(u_int < scene.interference_prob ? t_int : std::nan(""));
        continue;
      }
      path = a->path_m + AngleDependentDelayM(scene, a->angle_rad);
    } else {
      if (d.x() <= 0 || std::abs(angle) > half_beam || u_drop < scene.dropout_prob) {
        out.tof_s[i] = or_foreign(u_int < scene.interference_prob ? t_int : std::nan(""));
        continue;
      }
      path = first + AngleDependentDelayM(scene, angle);
    }
    path += scene.air_jitter_per_m * path * air;
    if (u_mp < scene.multipath_prob) {
      path += scene.multipath_extra_m[0] +
              extra * (scene.multipath_extra_m[1] - scene.multipath_extra_m[0]);
    }
    double tof = path / array.speed_of_sound_mps + trigger + noise;
    // A foreign pulse heard before the pod's own is what the receiver reports.
    if (u_int < scene.interference_prob && t_int < tof) tof = t_int;
    tof = (tof > 0 && tof <= kMaxTofS) ? tof : std::nan("");
    out.tof_s[i] = or_foreign(tof);
  }
  return out;
}

std::vector<SweepSample> SimulateSweep(const Scene& scene, const SonarArray& array, uint64_t seed,
                                       double x_min, double x_max, double y_min, double y_max,
                                       double step, int repeats) {
  Rng rng(seed, 40), extra(seed, 41);
  SonarSurroundings open_space;
  if (scene.interference_prob > 0 || scene.air_jitter_per_m > 0) open_space.rng = &extra;
  std::vector<SweepSample> out;
  const Eigen::Vector3d o = array.Origin();
  double t = 0;
  const int nx = static_cast<int>(std::floor((x_max - x_min) / step + 1e-9)) + 1;
  const int ny = static_cast<int>(std::floor((y_max - y_min) / step + 1e-9)) + 1;
  for (int ix = 0; ix < nx; ++ix) {
    for (int iy = 0; iy < ny; ++iy) {
      for (int k = 0; k < repeats; ++k) {
        SweepSample s;
        s.x_u = x_min + ix * step;
        s.y_u = y_min + iy * step;
        // A pod held at a random height within the person's range, its wearer facing any way.
        const double z = std::clamp(rng.Uniform(-0.35, 0.25), -0.9 * s.x_u, 0.9 * s.x_u);
        const Eigen::Vector3d pod = o + Eigen::Vector3d(std::sqrt(s.x_u * s.x_u - z * z), s.y_u, z);
        const double heading = rng.Uniform(-M_PI, M_PI);
        s.reading = SimulateSonarReading(scene, array, t, pod, heading, rng, open_space);
        t += 1.0 / scene.sonar_rate_hz;
        out.push_back(s);
      }
    }
  }
  return out;
}

}  // namespace camsonar
