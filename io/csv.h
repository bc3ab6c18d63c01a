// Strict CSV: a fixed header, a fixed column count, numbers that parse to the last character.
// Readers built on it report the first offending line and never return partial tables.
#pragma once

#include <cstdint>
#include <cstdio>
#include <string>
#include <vector>

namespace camsonar {

struct CsvRow {
  int line = 0;                     // 1-based line number in the file
  std::vector<std::string> fields;  // trimmed of surrounding blanks
};

// Reads `path` row by row, requiring its first line to equal `header` (comma separated). Blank
// lines and lines starting with '#' are skipped. Throws InputError on a missing file, a wrong
// header, a line over 64 KiB or a row whose column count differs from the header's. Memory is
// one line, whatever the file's length: the long-log readers stream through it.
class CsvReader {
 public:
  CsvReader(const std::string& path, const std::vector<std::string>& header);
  ~CsvReader();
  CsvReader(const CsvReader&) = delete;
  CsvReader& operator=(const CsvReader&) = delete;
  // The next data row into *row; false at the end of the file.
  bool Next(CsvRow* row);
  const std::string& path() const { return path_; }
  // How far into the file reading has come, for progress.
  std::uintmax_t bytes_read() const;

 private:
  std::string path_;
  std::vector<std::string> header_;
  struct Impl;
  Impl* impl_;
};

// The columns of a track output's trajectory, <estimator>.csv (docs/run-format.md).
const std::vector<std::string>& TrajectoryCsvHeader();

// Every row of `path` at once (CsvReader's checks).
std::vector<CsvRow> ReadCsv(const std::string& path, const std::vector<std::string>& header);

// Parses one field as a finite double. With `allow_missing`, an empty field or "nan" (any case)
// gives NaN. Throws InputError naming the file, line and column otherwise.
double ParseCsvNumber(const std::string& path, const CsvRow& row, size_t column,
                      const std::vector<std::string>& header, bool allow_missing = false);

// A time stamp, seconds: a finite number of magnitude at most kMaxTimeS (Unix epoch stamps
// fit; 1e308 would overflow every later computation that scales it).
constexpr double kMaxTimeS = 1e10;
double ParseCsvTime(const std::string& path, const CsvRow& row, size_t column,
                    const std::vector<std::string>& header);

// Writes rows with fixed formatting, so that the same values give the same bytes.
class CsvWriter {
 public:
  CsvWriter(const std::string& path, const std::vector<std::string>& header);
  ~CsvWriter();
  CsvWriter(const CsvWriter&) = delete;
  CsvWriter& operator=(const CsvWriter&) = delete;

  CsvWriter& Field(double value, int decimals);           // NaN is written as "nan"
  CsvWriter& FieldSignificant(double value, int digits);  // %.*g, for variances
  CsvWriter& Field(long value);
  CsvWriter& Field(const std::string& value);
  void EndRow();
  // Flushes and closes; throws InputError when the disk write failed.
  void Close();

 private:
  void Separator();
  std::string path_;
  std::FILE* file_ = nullptr;
  bool first_in_row_ = true;
};

}  // namespace camsonar
