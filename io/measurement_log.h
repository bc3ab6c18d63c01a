// The measurement log (docs/run-format.md, measurements.csv): every front end's output and every
// estimator's input. One row per measurement, in arrival order:
//   arrival_t, t, sensor, z0, z1, c00, c01, c11
// camera: z = (u, v) in pixels, covariance in px^2; sonar: z = (x_U, y_U) in metres (eq.
// sonar_measure), covariance in m^2. t is when the measurement was taken; arrival_t (>= t) when
// it became available, so a log can carry late, out-of-order measurements.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "io/csv.h"
#include "models/measurement.h"

namespace camsonar {

// Row by row, with every check ReadMeasurementLog makes (InputError with file and line): memory
// is one row, whatever the log's length.
class MeasurementLogReader {
 public:
  explicit MeasurementLogReader(const std::string& path);
  bool Next(Measurement* m);  // false at the end of the log
  const std::string& path() const { return csv_.path(); }
  std::uintmax_t bytes_read() const { return csv_.bytes_read(); }

 private:
  CsvReader csv_;
  CsvRow row_;
  double last_arrival_ = -1e300;
};

class MeasurementLogWriter {
 public:
  explicit MeasurementLogWriter(const std::string& path);
  void Add(const Measurement& m);
  void Close();  // throws InputError when the disk write failed

 private:
  CsvWriter csv_;
};

std::vector<Measurement> ReadMeasurementLog(const std::string& path);
void WriteMeasurementLog(const std::vector<Measurement>& log, const std::string& path);

}  // namespace camsonar
