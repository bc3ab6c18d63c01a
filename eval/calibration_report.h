// What `camsonar calibrate` writes: calibration.yaml (io/calibration_file.h), metrics.json with
// every parameter's value, standard deviation, bound and error where the truth is known, the
// warnings, and report.png (whitened residuals per sensor before and after, the offset's
// likelihood profile); and the table it prints.
#pragma once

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
  double q_ratio = 1, camera_scale_ratio = 1, sonar_scale_ratio = 1;
};
CalibrationErrors ErrorsAgainst(const CalibrationResult& r, const CalibrationFile& truth);

// The table for the terminal: each parameter's value, standard deviation (and bound, error).
std::string FormatCalibration(const CalibrationResult& r, const CalibrationVector* true_values);

void WriteCalibrationMetrics(const CalibrationResult& r, const CalibrationVector* true_values,
                             const CalibrationFile* truth, double seconds, const std::string& path);
void WriteCalibrationPlot(const CalibrationResult& r, const std::string& path);

}  // namespace camsonar
