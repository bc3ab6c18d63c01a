#include "io/measurement_log.h"

#include <cmath>

#include "io/input_error.h"
#include "io/input_file.h"

namespace camsonar {
namespace {
const std::vector<std::string> kHeader = {"arrival_t", "t",   "sensor", "z0",
                                          "z1",        "c00", "c01",    "c11"};
}

MeasurementLogReader::MeasurementLogReader(const std::string& path) : csv_(path, kHeader) {}

bool MeasurementLogReader::Next(Measurement* out) {
  if (!csv_.Next(&row_)) return false;
  const std::string& path = csv_.path();
  const CsvRow& row = row_;
  Measurement m;
  m.arrival_t = ParseCsvTime(path, row, 0, kHeader);
  m.t = ParseCsvTime(path, row, 1, kHeader);
  const std::string& sensor = row.fields[2];
  if (sensor == "camera") {
    m.sensor = Sensor::kCamera;
  } else if (sensor == "sonar") {
    m.sensor = Sensor::kSonar;
  } else {
    throw InputError(
        path, row.line,
        "column 3 (sensor): " + Excerpt(sensor) + " is not a sensor (camera or sonar)");
  }
  m.z << ParseCsvNumber(path, row, 3, kHeader), ParseCsvNumber(path, row, 4, kHeader);
  const double c00 = ParseCsvNumber(path, row, 5, kHeader);
  const double c01 = ParseCsvNumber(path, row, 6, kHeader);
  const double c11 = ParseCsvNumber(path, row, 7, kHeader);
  if (m.t < 0) throw InputError(path, row.line, "column 2 (t): time is negative");
  if (m.arrival_t < m.t) {
    throw InputError(path, row.line,
                     "arrival_t is before t: a measurement cannot arrive "
                     "before it is taken");
  }
  if (m.arrival_t < last_arrival_) {
    throw InputError(path, row.line, "arrival_t goes backwards: rows must be in arrival order");
  }
  if (!(c00 > 0 && c11 > 0 && c00 * c11 - c01 * c01 > 0)) {
    throw InputError(path, row.line, "covariance [c00 c01; c01 c11] is not positive definite");
  }
  // Positive definite is not enough: 1e-150 passes and makes every later inverse overflow.
  // Each variance within [1e-12, 1e12] (sigma from 1 micrometre or pixel to 10^6), and the
  // ratio of the eigenvalues at most 1e12.
  const double mean = 0.5 * (c00 + c11),
               spread = std::sqrt(0.25 * (c00 - c11) * (c00 - c11) + c01 * c01);
  if (!(c00 >= 1e-12 && c00 <= 1e12 && c11 >= 1e-12 && c11 <= 1e12) ||
      !(mean - spread > 1e-12 * (mean + spread))) {
    throw InputError(path, row.line,
                     "covariance [c00 c01; c01 c11] is outside [1e-12, 1e12] or nearly singular "
                     "(eigenvalue ratio above 1e12)");
  }
  last_arrival_ = m.arrival_t;
  m.covariance << c00, c01, c01, c11;
  *out = m;
  return true;
}

std::vector<Measurement> ReadMeasurementLog(const std::string& path) {
  MeasurementLogReader reader(path);
  std::vector<Measurement> out;
  Measurement m;
  while (reader.Next(&m)) out.push_back(m);
  return out;
}

MeasurementLogWriter::MeasurementLogWriter(const std::string& path) : csv_(path, kHeader) {}

void MeasurementLogWriter::Add(const Measurement& m) {
  const int zdec = m.sensor == Sensor::kCamera ? 4 : 6;
  csv_.Field(m.arrival_t, 6).Field(m.t, 6).Field(std::string(SensorName(m.sensor)));
  csv_.Field(m.z(0), zdec).Field(m.z(1), zdec);
  csv_.FieldSignificant(m.covariance(0, 0), 10)
      .FieldSignificant(m.covariance(0, 1), 10)
      .FieldSignificant(m.covariance(1, 1), 10);
  csv_.EndRow();
}

void MeasurementLogWriter::Close() { csv_.Close(); }

void WriteMeasurementLog(const std::vector<Measurement>& log, const std::string& path) {
  MeasurementLogWriter w(path);
  for (const Measurement& m : log) w.Add(m);
  w.Close();
}

}  // namespace camsonar
