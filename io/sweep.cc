#include "io/sweep.h"

#include <cmath>

#include "io/csv.h"
#include "io/input_error.h"

namespace camsonar {

namespace {
const std::vector<std::string> kSweepHeader = {"t",     "x_u",   "y_u",  "tof_1",
                                               "tof_2", "tof_3", "tof_4"};
}

void WriteSweepCsv(const std::vector<SweepSample>& sweep, const std::string& path) {
  CsvWriter w(path, kSweepHeader);
  for (const SweepSample& s : sweep) {
    w.Field(s.reading.t, 6).Field(s.x_u, 6).Field(s.y_u, 6);
    for (double tof : s.reading.tof_s) w.Field(tof, 9);
    w.EndRow();
  }
  w.Close();
}

std::vector<SweepSample> ReadSweepCsv(const std::string& path) {
  std::vector<SweepSample> out;
  for (const CsvRow& row : ReadCsv(path, kSweepHeader)) {
    SweepSample s;
    s.reading.t = ParseCsvTime(path, row, 0, kSweepHeader);
    s.x_u = ParseCsvNumber(path, row, 1, kSweepHeader);
    s.y_u = ParseCsvNumber(path, row, 2, kSweepHeader);
    if (!(s.x_u > 0)) throw InputError(path, row.line, "column 2 (x_u): must be positive");
    for (int i = 0; i < kNumReceivers; ++i) {
      const double tof = ParseCsvNumber(path, row, 3 + i, kSweepHeader, true);
      if (!std::isnan(tof) && !(tof > 0 && tof <= kMaxTofS)) {
        throw InputError(path, row.line,
                         "column " + std::to_string(4 + i) + " (" + kSweepHeader[3 + i] +
                             "): out of physical range (0, " + std::to_string(kMaxTofS) + "] s");
      }
      s.reading.tof_s[i] = tof;
    }
    out.push_back(s);
  }
  return out;
}

}  // namespace camsonar
