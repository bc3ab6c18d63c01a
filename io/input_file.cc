#include "io/input_file.h"

#include <cstdio>
#include <filesystem>

#include "io/input_error.h"

namespace camsonar {

void RequireRegularFile(const std::string& path, const std::string& what,
                        std::uintmax_t max_bytes) {
  namespace fs = std::filesystem;
  std::error_code ec;
  const fs::file_status st = fs::status(path, ec);
  if (ec && ec != std::errc::no_such_file_or_directory)
    throw InputError(path, 0, "cannot read " + what + ": " + ec.message());
  if (!fs::exists(st)) throw InputError(path, 0, "missing " + what);
  if (!fs::is_regular_file(st))
    throw InputError(path, 0, "is not a regular file (" + what + " expected)");
  const std::uintmax_t size = fs::file_size(path, ec);
  if (ec) throw InputError(path, 0, "cannot read " + what + ": " + ec.message());
  if (size > max_bytes)
    throw InputError(path, 0,
                     what + " of " + std::to_string(size) + " bytes; at most " +
                         std::to_string(max_bytes) + " are read");
}

std::string Excerpt(const std::string& text, size_t max_chars) {
  std::string out = "'";
  size_t shown = 0;
  for (unsigned char c : text) {
    if (shown >= max_chars) break;
    if (c >= 0x20 && c < 0x7f && c != '\'') {
      out += static_cast<char>(c);
    } else {
      char buf[8];
      std::snprintf(buf, sizeof buf, "\\x%02X", c);
      out += buf;
    }
    ++shown;
  }
  out += "'";
  if (text.size() > max_chars) out += "... (" + std::to_string(text.size()) + " bytes)";
  return out;
}

}  // namespace camsonar
