// calibration.yaml: what `camsonar calibrate` estimates and `track` applies on top of run.yaml
// (docs/calibration.md). Any subset of the fields may be present; the camera's use run.yaml's
// names.
#pragma once

#include <Eigen/Core>
#include <array>
#include <string>
#include <vector>

#include "io/run.h"
#include "models/measurement.h"

namespace camsonar {

struct CalibrationFile {
  bool has_extrinsics = false;
  Eigen::Matrix3d R_cam_robot = Eigen::Matrix3d::Identity();
  Eigen::Vector3d t_cam_robot = Eigen::Vector3d::Zero();
  // The camera clock minus the sonar clock, seconds: a camera stamp t was taken at sonar time
  // t - time_offset_s.
  bool has_time_offset = false;
  double time_offset_s = 0;
  // Noise levels: the process noise per axis (the motion model's units; 0: not given) and the
  // factors on the logged camera and sonar covariances.
  double q = 0;
  bool has_scales = false;
  double camera_scale = 1, sonar_scale = 1;
  // The sonar receivers' positions in the robot frame (run.yaml's sonar.receivers): where
  // `calibrate --params=sonar_origin` moved the receiver line.
  bool has_receivers = false;
  std::array<Eigen::Vector3d, kNumReceivers> receivers{};
};

// InputError (file and field) on an unknown field, a value out of range, a rotation that is
// not orthonormal with determinant +1 or receivers not on one line parallel to y.
CalibrationFile ReadCalibrationFile(const std::string& path);
void WriteCalibrationFile(const CalibrationFile& c, const std::string& path);

// run.yaml's extrinsics (and receivers) replaced; camera measurements moved to the sonar clock (t
// and arrival_t minus the offset) and the log re-sorted by arrival; covariances scaled.
void ApplyCalibration(const CalibrationFile& c, RunConfig* config, std::vector<Measurement>* log);

}  // namespace camsonar
