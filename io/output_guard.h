// What an output path may replace. Every command writes its results under a temporary name and
// renames them into place; before it does any work it must know that the rename loses nothing:
// an output that is, or holds, one of the command's inputs is refused, and an existing target is
// replaced only when it is an earlier output of ours (a directory carrying kOutputMarker, or a
// file that `ours` recognises). Both throw InputError, so the CLI exits 2 with the path named.
#pragma once

#include <functional>
#include <string>
#include <vector>

namespace camsonar {

// The file every output directory carries: its presence is what makes a directory replaceable.
inline constexpr const char* kOutputMarker = ".camsonar-output";

enum class OutputKind { kDirectory, kFile };

// `inputs`: every path the command reads (empty strings are skipped). For kFile, `ours` says
// whether an existing file is one we wrote (for example by its format header); without it an
// existing file is never replaced.
void CheckOutputTarget(const std::string& target, const std::vector<std::string>& inputs,
                       OutputKind kind, const std::function<bool(const std::string&)>& ours = {});

// A name beside `path` that does not exist yet (path + ".tmp-PID-N" + suffix), for writing a
// file or directory that is then renamed onto `path`.
std::string FreshPathBeside(const std::string& path, const std::string& suffix = "");

// True when the first bytes of the file at `path` contain `signature`.
bool FileStartsWithin(const std::string& path, const std::string& signature, size_t bytes = 512);

}  // namespace camsonar
