#include "io/csv.h"

#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "io/input_error.h"
#include "io/input_file.h"

namespace camsonar {
namespace {

std::string Trim(const std::string& s) {
  size_t b = 0, e = s.size();
  while (b < e && std::isspace(static_cast<unsigned char>(s[b]))) ++b;
  while (e > b && std::isspace(static_cast<unsigned char>(s[e - 1]))) --e;
  return s.substr(b, e - b);
}

std::vector<std::string> Split(const std::string& line) {
  std::vector<std::string> out;
  std::string field;
  std::istringstream in(line);
  while (std::getline(in, field, ',')) out.push_back(Trim(field));
  if (!line.empty() && line.back() == ',') out.push_back("");
  return out;
}

// One line into *line without its '\n'; false at the end of the input. Stops reading at
// kMaxLineBytes + 1 characters, so a file without newlines is never read into memory whole.
constexpr size_t kMaxLineBytes = 65536;
bool ReadLine(std::istream& in, std::string* line) {
  line->clear();
  std::streambuf* sb = in.rdbuf();
  for (;;) {
    const int c = sb->sbumpc();
    if (c == std::char_traits<char>::eof()) {
      in.setstate(std::ios::eofbit);
      return !line->empty();
    }
    if (c == '\n') return true;
    line->push_back(static_cast<char>(c));
    if (line->size() > kMaxLineBytes) return true;
  }
}

std::string Join(const std::vector<std::string>& v) {
  std::string out;
  for (size_t i = 0; i < v.size(); ++i) out += (i ? "," : "") + v[i];
  return out;
}

}  // namespace

struct CsvReader::Impl {
  std::ifstream in;
  std::string line;
  int line_no = 0;
};

CsvReader::CsvReader(const std::string& path, const std::vector<std::string>& header)
    : path_(path), header_(header), impl_(new Impl) {
  try {
    RequireRegularFile(path, "file");
    impl_->in.open(path);
    if (!impl_->in) throw InputError(path, 0, "cannot open file");
    CsvRow first;
    bool have_header = false;
    std::string trimmed;
    while (ReadLine(impl_->in, &impl_->line)) {
      ++impl_->line_no;
      if (impl_->line.size() > kMaxLineBytes)
        throw InputError(path, impl_->line_no, "line longer than 65536 bytes");
      if (!impl_->line.empty() && impl_->line.back() == '\r') impl_->line.pop_back();
      trimmed = Trim(impl_->line);
      if (trimmed.empty() || trimmed[0] == '#') continue;
      have_header = true;
      break;
    }
    if (impl_->in.bad()) throw InputError(path, impl_->line_no, "read error");
    if (!have_header) throw InputError(path, 0, "is empty, expected header '" + Join(header) + "'");
    if (Split(trimmed) != header) {
      throw InputError(path, impl_->line_no,
                       "header is " + Excerpt(trimmed) + ", expected '" + Join(header) + "'");
    }
  } catch (...) {
    delete impl_;
    throw;
  }
}

CsvReader::~CsvReader() { delete impl_; }

std::uintmax_t CsvReader::bytes_read() const {
  const std::streamoff at = impl_->in.rdbuf()->pubseekoff(0, std::ios::cur, std::ios::in);
  return at < 0 ? 0 : static_cast<std::uintmax_t>(at);
}

bool CsvReader::Next(CsvRow* row) {
  std::string& line = impl_->line;
  while (ReadLine(impl_->in, &line)) {
    ++impl_->line_no;
    if (line.size() > kMaxLineBytes)
      throw InputError(path_, impl_->line_no, "line longer than 65536 bytes");
    if (!line.empty() && line.back() == '\r') line.pop_back();
    const std::string trimmed = Trim(line);
    if (trimmed.empty() || trimmed[0] == '#') continue;
    std::vector<std::string> fields = Split(trimmed);
    if (fields.size() != header_.size()) {
      throw InputError(path_, impl_->line_no,
                       "has " + std::to_string(fields.size()) + " columns, expected " +
                           std::to_string(header_.size()) + " (" + Join(header_) + ")");
    }
    row->line = impl_->line_no;
    row->fields = std::move(fields);
    return true;
  }
  if (impl_->in.bad()) throw InputError(path_, impl_->line_no, "read error");
  return false;
}

const std::vector<std::string>& TrajectoryCsvHeader() {
  static const std::vector<std::string> header = {"t", "x", "y", "z", "var_x", "var_y", "var_z"};
  return header;
}

std::vector<CsvRow> ReadCsv(const std::string& path, const std::vector<std::string>& header) {
  CsvReader reader(path, header);
  std::vector<CsvRow> rows;
  CsvRow row;
  while (reader.Next(&row)) rows.push_back(std::move(row));
  return rows;
}

double ParseCsvNumber(const std::string& path, const CsvRow& row, size_t column,
                      const std::vector<std::string>& header, bool allow_missing) {
  const std::string& s = row.fields.at(column);
  const std::string where = "column " + std::to_string(column + 1) + " (" + header[column] + ")";
  std::string lower;
  for (char c : s) lower += static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  if (s.empty() || lower == "nan") {
    if (allow_missing) return std::nan("");
    throw InputError(path, row.line, where + ": a value is required here");
  }
  errno = 0;
  char* end = nullptr;
  const double v = std::strtod(s.c_str(), &end);
  if (end != s.c_str() + s.size() || errno == ERANGE || !std::isfinite(v)) {
    throw InputError(path, row.line, where + ": " + Excerpt(s) + " is not a finite number");
  }
  return v;
}

double ParseCsvTime(const std::string& path, const CsvRow& row, size_t column,
                    const std::vector<std::string>& header) {
  const double t = ParseCsvNumber(path, row, column, header);
  if (std::abs(t) > kMaxTimeS)
    throw InputError(path, row.line,
                     "column " + std::to_string(column + 1) + " (" + header[column] + "): " +
                         Excerpt(row.fields.at(column)) + " s is beyond the 1e10 s a time may be");
  return t;
}

CsvWriter::CsvWriter(const std::string& path, const std::vector<std::string>& header)
    : path_(path) {
  file_ = std::fopen(path.c_str(), "w");
  if (!file_) throw InputError(path, 0, "cannot create file");
  for (const auto& h : header) Field(h);
  EndRow();
}

CsvWriter::~CsvWriter() {
  if (file_) std::fclose(file_);
}

void CsvWriter::Separator() {
  if (!first_in_row_) std::fputc(',', file_);
  first_in_row_ = false;
}

CsvWriter& CsvWriter::Field(double value, int decimals) {
  Separator();
  if (std::isnan(value)) {
    std::fputs("nan", file_);
  } else {
    std::fprintf(file_, "%.*f", decimals, value);
  }
  return *this;
}

CsvWriter& CsvWriter::FieldSignificant(double value, int digits) {
  Separator();
  if (std::isnan(value)) {
    std::fputs("nan", file_);
  } else {
    std::fprintf(file_, "%.*g", digits, value);
  }
  return *this;
}

CsvWriter& CsvWriter::Field(long value) {
  Separator();
  std::fprintf(file_, "%ld", value);
  return *this;
}

CsvWriter& CsvWriter::Field(const std::string& value) {
  Separator();
  std::fputs(value.c_str(), file_);
  return *this;
}

void CsvWriter::EndRow() {
  std::fputc('\n', file_);
  first_in_row_ = true;
}

void CsvWriter::Close() {
  if (!file_) return;
  const bool failed = std::ferror(file_) != 0;
  const bool close_failed = std::fclose(file_) != 0;
  file_ = nullptr;
  if (failed || close_failed) throw InputError(path_, 0, "write failed (disk full?)");
}

}  // namespace camsonar
