// The measurement log (docs/run-format.md, measurements.csv): every front end's output and every
// estimator's input. One row per measurement, in arrival order:
//   arrival_t, t, sensor, z0, z1, c00, c01, c11
// camera: z = (u, v) in pixels, covariance in px^2; sonar: z = (x_U, y_U) in metres (eq.
// sonar_measure), covariance in m^2. t is when the measurement was taken; arrival_t (>= t) when
// it became available, so a log can carry late, out-of-order measurements.
#pragma once

#include <string>
#include <vector>

#include "models/measurement.h"

namespace camsonar {

std::vector<Measurement> ReadMeasurementLog(const std::string& path);
void WriteMeasurementLog(const std::vector<Measurement>& log, const std::string& path);

}  // namespace camsonar
