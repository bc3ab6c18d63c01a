// Renders the simulated camera: perspective floor and far layer (walls or buildings), panels
// (occluders, clutter) and people drawn far to near, then illumination change, motion blur and
// sensor noise. Also measures the target's true box and the fraction of it left visible.
#pragma once

#include <Eigen/Core>
#include <opencv2/core.hpp>
#include <vector>

#include "sim/world.h"

namespace camsonar {

class Renderer {
 public:
  // `camera` carries the run's intrinsics and extrinsics; the renderer assumes no distortion.
  Renderer(const Scene& scene, const World& world, const CameraModel& camera, uint64_t seed);

  // Draws the frame at time t into `bgr` (CV_8UC3, camera size). `box` is the target's full
  // extent (NaN fields when it cannot be projected); `visible` the fraction of its silhouette
  // that lies inside the image and in front of every other object. Called in time order (the
  // auto-exposure keeps state). With `bgr` null, the truth only: box and visible, the same as
  // a drawn frame's, and the sensor's state (auto-exposure, noise draws) stepped as a drawn
  // frame steps it, without the pixels (a sonar reading's instant needs no image).
  void Render(double t, cv::Mat* bgr, PixelBox* box, double* visible);

 private:
  struct Drawable;
  void BuildPanorama(Rng& rng);
  void BuildRayTables();
  void DrawBackground(const Pose2& robot, cv::Mat* bgr) const;
  void DrawShadows(const Pose2& robot, const std::vector<Eigen::Vector2d>& feet,
                   cv::Mat* bgr) const;
  double LightGain(double t) const;

  const Scene& scene_;
  const World& world_;
  CameraModel camera_;
  Rng rng_;
  cv::Mat panorama_;  // far layer: columns span 360 degrees of bearing, rows heights
  double panorama_top_m_ = 3.2;
  // Per pixel, fixed for the camera on the robot: floor hit point (robot frame) or far-layer
  // bearing and height.
  cv::Mat floor_x_, floor_y_, floor_dist_, far_bearing_, far_row_;
  cv::Mat fog_keep_, fog_add_;  // the floor's haze: light kept and grey added (CV_64F)
  std::vector<cv::Mat> noise_pos_, noise_neg_;
  std::vector<cv::Mat> unit_noise_;  // the sensor model's N(0, 1) patterns
  // Camera shake: pitch and roll (radians) at time t, each a sum of sinusoids.
  struct Wave {
    double amplitude, hz, phase;
  };
  std::vector<Wave> shake_pitch_, shake_roll_;
  void Shake(double t, cv::Mat* bgr, PixelBox* box) const;  // bgr null: the box only
  double exposure_ = 1.0, exposure_t_ = -1.0;
  void ApplySensor(double t, cv::Mat* bgr);  // bgr null: the state only
  struct LightEvent {
    double t0, duration, gain;
  };
  std::vector<LightEvent> light_events_;
};

}  // namespace camsonar
