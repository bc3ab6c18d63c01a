// Calibration from a recorded run (docs/calibration.md): the camera's extrinsics, the
// camera-sonar time offset and the noise levels, each with its standard deviation and, where
// the true values are known, its Cramer-Rao bound; parameters the run cannot determine are
// reported and held at their prior.
//
// How: the extrinsics are estimated jointly with the whole trajectory in the batch problem, from
// the smoothers' own residuals (the camera's with the extrinsics as parameters,
// problems/calibration_residuals.h). The offset and the noise levels maximise the likelihood of
// the measurements with the trajectory marginalised, which the EKF's innovations give exactly
// for a linear-Gaussian model (the prediction-error decomposition): a joint MAP over trajectory
// and noise would shrink the noise towards zero. The offset starts from a profile of that
// likelihood over +-0.5 s. The uncertainty of all parameters together is the inverse of the
// Fisher information of that marginal likelihood (from the innovations' sensitivities).
#pragma once

#include <Eigen/Core>
#include <array>
#include <functional>
#include <string>
#include <vector>

#include "estimator/estimate.h"
#include "io/run.h"
#include "models/measurement.h"

namespace camsonar {

// The parameter vector: corrections to run.yaml's extrinsics (a rotation vector in the camera
// frame, radians, and a translation, metres: R = Exp(omega) R0, t = Exp(omega) t0 + delta), the
// camera clock's offset (s), log of the process noise q, log of the camera and sonar covariance
// scales, and a shift of the sonar's receiver line (robot frame, metres: the receivers at
// run.yaml's plus this).
enum CalibrationParameter {
  kRotX,
  kRotY,
  kRotZ,
  kTransX,
  kTransY,
  kTransZ,
  kTimeOffset,
  kLogQ,
  kLogCameraScale,
  kLogSonarScale,
  kSonarOriginX,
  kSonarOriginY,
  kSonarOriginZ,
  kNumCalibrationParameters
};
using CalibrationVector = Eigen::Matrix<double, kNumCalibrationParameters, 1>;
const char* CalibrationParameterName(int i);

struct CalibrationOptions {
  // What to estimate (--params): the extrinsics, the offset, and each noise level.
  bool extrinsics = true, time_offset = true, q = true, camera_scale = true, sonar_scale = true;
  // The receiver line's origin, only where asked (--params=sonar_origin): without the truth a
  // shift of the sonar's frame is a shift of the trajectory and of the camera's translation.
  bool sonar_origin = false;
  bool use_truth = false;  // the trajectory from truth.csv instead of estimated with it
  // The camera measurements come from a tracker started on the box run.yaml's extrinsics project
  // from person.initial_position (the front ends ran on the run's frames): the corrected camera
  // sees the initial position at that box's centre, the point the tracker followed, and the
  // translation across the optical axis is derived, not estimated (AnchorTranslation,
  // docs/calibration.md). Off for exact-model measurement logs.
  bool anchor_initial_box = false;
  EstimatorOptions estimator;  // motion model (its q the starting value), initial prior
  // The prior: a standard deviation per parameter, what a run that says nothing leaves. A
  // parameter whose posterior standard deviation is more than kHeldRatio of it is not
  // determined by the run: warned about and held at the prior's value.
  double prior_rotation_rad = 10 * 3.14159265358979 / 180, prior_translation_m = 0.3,
         prior_time_offset_s = 0.5, prior_log_scale = 1.0, prior_sonar_origin_m = 0.3;
  double offset_range_s = 0.5;  // the offset profile's half-width
  int max_rounds = 4;
  std::function<void(const std::string&)> progress;
};
inline constexpr double kHeldRatio = 0.5;

struct CalibrationResult {
  CalibrationVector value = CalibrationVector::Zero();  // the estimate (held ones at the prior)
  // Standard deviations: robust to errors correlated in time (the sandwich, what is reported
  // and tested for observability), and as the information alone says (white errors).
  CalibrationVector std_dev = CalibrationVector::Constant(std::nan(""));
  CalibrationVector white_std_dev = CalibrationVector::Constant(std::nan(""));
  int hac_lags = 0;  // lags of the long-run covariance (measurements)
  CalibrationVector bound = CalibrationVector::Constant(std::nan(""));  // CRLB at the true values
  std::array<bool, kNumCalibrationParameters> estimated{}, held{};
  // Derived from the others by the initial box's anchor (translation x, y): value and sd by the
  // delta method, no bound.
  std::array<bool, kNumCalibrationParameters> anchored{};
  // With the anchor and the true values: the true translation the anchor implies (the true
  // rotation and depth, across the axis where the tracker's start puts it), what the run can
  // determine; NaN otherwise.
  Eigen::Vector3d t_cam_robot_anchored_truth = Eigen::Vector3d::Constant(std::nan(""));
  std::vector<std::string> warnings;
  // The corrected calibration itself.
  Eigen::Matrix3d R_cam_robot;
  Eigen::Vector3d t_cam_robot;
  double time_offset_s = 0, q = 0, camera_scale = 1, sonar_scale = 1;
  std::array<Eigen::Vector3d, kNumReceivers> receivers{};
  // Eigenvalues of the run's information, each parameter scaled by its prior deviation (a
  // direction with eigenvalue under 3 is one the run shrinks by less than half).
  std::vector<double> scaled_information_eigenvalues;
  int rank = 0;
  int rounds = 0, likelihood_evaluations = 0, batch_iterations = 0;
  double log_likelihood_before = 0, log_likelihood = 0, batch_cost = 0;
  std::vector<std::pair<double, double>> offset_profile;  // (offset s, log-likelihood)
  // Where truth.csv exists: the camera covariance factor that makes the EKF consistent (NEES 3
  // against the truth) with the estimated extrinsics and offset, the sonar's estimated factor
  // and the motion model's own q; NaN when no factor in [1/150, 150] does.
  double consistent_camera_scale = std::nan("");
  // Whitened innovation norms per measurement before and after, by sensor, for the report.
  struct Residual {
    double t;
    Sensor sensor;
    double before, after;
  };
  std::vector<Residual> residuals;
};

// The true values, where a simulated run has them (calibration_truth.yaml), as a parameter
// vector relative to `config`; `receivers` the true receivers (run.yaml's when not given).
CalibrationVector CalibrationVectorOf(
    const RunConfig& config, const Eigen::Matrix3d& R, const Eigen::Vector3d& t,
    double time_offset_s, double q, double camera_scale, double sonar_scale,
    const std::array<Eigen::Vector3d, kNumReceivers>* receivers = nullptr);

// `log`: the measurement log (camera stamps on the camera's clock); `truth`: truth.csv's samples
// (needed with use_truth, optional otherwise); `true_values`: where known, for the bounds.
// Throws std::invalid_argument when the run is too short to calibrate.
CalibrationResult Calibrate(const std::vector<Measurement>& log, const RunConfig& config,
                            const std::vector<TruthSample>& truth,
                            const CalibrationOptions& options,
                            const CalibrationVector* true_values = nullptr);

}  // namespace camsonar
