// A sonar calibration sweep (docs/scenes.md, sweep.csv): readings at known (x_U, y_U), the
// training data of the per-receiver GPR models. Real sweeps use the same file.
#pragma once

#include <string>
#include <vector>

#include "io/run.h"

namespace camsonar {

struct SweepSample {
  double x_u = 0, y_u = 0;  // eq. (sonar_measure) coordinates of the pod
  SonarReading reading;
};

void WriteSweepCsv(const std::vector<SweepSample>& sweep, const std::string& path);
std::vector<SweepSample> ReadSweepCsv(const std::string& path);

}  // namespace camsonar
