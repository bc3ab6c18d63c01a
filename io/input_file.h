// Checks every reader makes before it opens untrusted input: the path is a regular file (a FIFO
// would block, a device or a directory is not input) of bounded size, and what a message quotes
// of its content is short and printable.
#pragma once

#include <cstdint>
#include <string>

namespace camsonar {

// InputError naming `path` unless it is an existing regular file (symbolic links followed) of
// at most `max_bytes`. `what` names it in the message ("file", "scene file", ...).
void RequireRegularFile(const std::string& path, const std::string& what,
                        std::uintmax_t max_bytes = std::uintmax_t{4} << 30);

// Input quoted in a message: in single quotes, at most `max_chars` characters, bytes outside
// printable ASCII written as \xNN (a BOM shows as \xEF\xBB\xBF), and the full length given when
// it is cut.
std::string Excerpt(const std::string& text, size_t max_chars = 60);

}  // namespace camsonar
