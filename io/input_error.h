// The one error type every reader throws: it names the file and, where there is one, the line,
// so that the CLI can print "sonar.csv:17: ..." and exit with status 2.
#pragma once

#include <stdexcept>
#include <string>

namespace camsonar {

class InputError : public std::runtime_error {
 public:
  InputError(const std::string& file, int line, const std::string& what)
      : std::runtime_error(Format(file, line, what)), file_(file), line_(line) {}
  const std::string& file() const { return file_; }
  int line() const { return line_; }  // 0 when the error is not tied to one line

 private:
  static std::string Format(const std::string& file, int line, const std::string& what) {
    return line > 0 ? file + ":" + std::to_string(line) + ": " + what : file + ": " + what;
  }
  std::string file_;
  int line_;
};

}  // namespace camsonar
