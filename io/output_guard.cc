#include "io/output_guard.h"

#include <unistd.h>

#include <atomic>
#include <filesystem>
#include <fstream>

#include "io/input_error.h"

namespace camsonar {
namespace fs = std::filesystem;
namespace {

// The absolute, normalised path, symbolic links resolved as far as the path exists.
fs::path Resolved(const std::string& p) {
  std::error_code ec;
  fs::path r = fs::weakly_canonical(fs::absolute(p), ec);
  if (ec) throw InputError(p, 0, "cannot be resolved: " + ec.message());
  return r;
}

// `inner` equals `outer` or lies below it.
bool Within(const fs::path& inner, const fs::path& outer) {
  auto i = inner.begin();
  for (auto o = outer.begin(); o != outer.end(); ++o, ++i) {
    if (o->empty()) continue;  // a trailing separator
    if (i == inner.end() || *i != *o) return false;
  }
  return true;
}

}  // namespace

void CheckOutputTarget(const std::string& target, const std::vector<std::string>& inputs,
                       OutputKind kind, const std::function<bool(const std::string&)>& ours) {
  if (target.empty()) throw InputError("--out", 0, "is empty");
  const fs::path t = Resolved(target);
  if (t == t.root_path()) throw InputError(target, 0, "is the file system's root");
  for (const std::string& in : inputs) {
    if (in.empty()) continue;
    if (Within(Resolved(in), t))
      throw InputError(target, 0,
                       "is (or holds) the input " + in +
                           "; writing the output there would replace it (choose another --out)");
  }
  std::error_code ec;
  const fs::file_status st = fs::symlink_status(target, ec);
  if (ec || !fs::exists(st)) return;
  if (kind == OutputKind::kDirectory) {
    if (!fs::is_directory(st) || !fs::exists(fs::path(target) / kOutputMarker, ec))
      throw InputError(target, 0,
                       std::string("exists and is not an earlier output of camsonar (no ") +
                           kOutputMarker +
                           " inside); camsonar replaces only its own outputs: remove it or "
                           "choose another --out");
    return;
  }
  if (!fs::is_regular_file(st) || !ours || !ours(target))
    throw InputError(target, 0,
                     "exists and is not a file camsonar wrote; camsonar replaces only its own "
                     "outputs: remove it or choose another --out");
}

std::string FreshPathBeside(const std::string& path, const std::string& suffix) {
  static std::atomic<unsigned> counter{0};
  for (int attempt = 0; attempt < 1000; ++attempt) {
    const std::string p =
        path + ".tmp-" + std::to_string(::getpid()) + "-" + std::to_string(counter++) + suffix;
    std::error_code ec;
    if (!fs::exists(fs::symlink_status(p, ec))) return p;
  }
  throw InputError(path, 0, "no free temporary name beside it");
}

bool FileStartsWithin(const std::string& path, const std::string& signature, size_t bytes) {
  std::ifstream in(path, std::ios::binary);
  std::string head(bytes, '\0');
  in.read(head.data(), static_cast<std::streamsize>(bytes));
  head.resize(static_cast<size_t>(in.gcount()));
  return head.find(signature) != std::string::npos;
}

}  // namespace camsonar
