#pragma once

#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

namespace camsonar::testing {

// A fresh directory under the system temp dir, removed at the end of the test.
class TempDir {
 public:
  TempDir() {
    std::string tmpl = (std::filesystem::temp_directory_path() / "camsonar-test-XXXXXX").string();
    path_ = mkdtemp(tmpl.data());
  }
  ~TempDir() { std::filesystem::remove_all(path_); }
  const std::string& path() const { return path_; }
  std::string File(const std::string& name) const { return path_ + "/" + name; }

 private:
  std::string path_;
};

// A shell command's exit status (-1 when it did not exit) and its stdout and stderr together.
struct ShellResult {
  int status;
  std::string output;
};
inline ShellResult RunShell(const std::string& cmd) {
  FILE* p = popen(("{ " + cmd + "\n} 2>&1").c_str(), "r");
  std::string out;
  char buf[4096];
  size_t n;
  while ((n = fread(buf, 1, sizeof buf, p)) > 0) out.append(buf, n);
  const int status = pclose(p);
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, out};
}

inline void WriteText(const std::string& path, const std::string& text) {
  std::ofstream(path) << text;
}

inline std::string ReadText(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

// PETS 2009 S2L1 as Debian's opencv-doc ships it, or $CAMSONAR_VTEST: the real footage the
// regression tests use when it is there (they skip with SkipWithoutVtest's message otherwise).
inline std::string VtestVideo() {
  if (const char* env = std::getenv("CAMSONAR_VTEST"); env && *env) return env;
  return "/usr/share/doc/opencv-doc/examples/data/vtest.avi";
}
inline std::string NoVtestMessage(const std::string& video) {
  return "no " + video +
         " (scripts/fetch-vtest.sh fetches it; or apt-get install opencv-doc, or set "
         "CAMSONAR_VTEST)";
}

}  // namespace camsonar::testing
