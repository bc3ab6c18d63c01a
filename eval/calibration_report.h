// What `camsonar calibrate` writes: calibration.yaml (io/calibration_file.h), metrics.json with
// every parameter's value, standard deviation, bound and error where the truth is known, the
// warnings, and report.png (whitened residuals per sensor before and after, the offset's
// likelihood profile); and the table it prints.
#pragma once

#include <cmath>
#include <string>

#include "estimator/calibration.h"
#include "io/calibration_file.h"

namespace camsonar {

// The estimated calibration as a file (only what was estimated and not held).
CalibrationFile CalibrationFileOf(const CalibrationResult& r);

// Errors of the estimate against the true values (rotation angle in degrees, translation in
// metres, offset in seconds, scales as ratios).
struct CalibrationErrors {
  double rotation_deg = 0, translation_m = 0, time_offset_s = 0;
  // Along the optical axis; and, with the initial box's anchor, against the translation the
  // anchor implies at the true rotation (what the run can determine; NaN without the anchor).
  double translation_axis_m = 0, translation_anchored_m = std::nan("");
  double q_ratio = 1, camera_scale_ratio = 1, sonar_scale_ratio = 1;
  // The receiver line's centre against the truth's, where calibration_truth.yaml gives it.
  double sonar_origin_m = std::nan("");
};
CalibrationErrors ErrorsAgainst(const CalibrationResult& r, const CalibrationFile& truth);

// The table for the terminal: each parameter's value, standard deviation (and bound, error).
std::string FormatCalibration(const CalibrationResult& r, const CalibrationVector* true_values);

void WriteCalibrationMetrics(const CalibrationResult& r, const CalibrationVector* true_values,
                             const CalibrationFile* truth, double seconds, const std::string& path);
void WriteCalibrationPlot(const CalibrationResult& r, const std::string& path);

}  // namespace camsonar
