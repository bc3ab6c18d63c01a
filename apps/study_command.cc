#include "apps/study_command.h"

#include <fcntl.h>
#include <spawn.h>
#include <sys/file.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <stdexcept>

#include "eval/study.h"
#include "io/input_error.h"
#include "io/input_file.h"
#include "io/output_guard.h"

extern char** environ;

namespace camsonar {
namespace fs = std::filesystem;

namespace {

std::string CommandLine(const std::string& exe, const std::vector<std::string>& args) {
  std::string s = ShellQuote(exe);
  for (const std::string& a : args) s += " " + ShellQuote(a);
  return s;
}

// Starts `exe args...` with stdout and stderr appended to `log` ("" : inherited).
pid_t Start(const std::string& exe, const std::vector<std::string>& args, const std::string& log) {
  std::vector<std::string> words = {exe};
  words.insert(words.end(), args.begin(), args.end());
  std::vector<char*> argv;
  for (std::string& w : words) argv.push_back(w.data());
  argv.push_back(nullptr);
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  if (!log.empty()) {
    posix_spawn_file_actions_addopen(&actions, 1, log.c_str(), O_WRONLY | O_CREAT | O_APPEND, 0644);
    posix_spawn_file_actions_adddup2(&actions, 1, 2);
  }
  pid_t pid = -1;
  const int rc = posix_spawn(&pid, exe.c_str(), &actions, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  if (rc != 0) throw std::runtime_error("cannot start " + exe + ": " + std::strerror(rc));
  return pid;
}

int ExitStatus(int status) {
  if (WIFEXITED(status)) return WEXITSTATUS(status);
  return 128 + (WIFSIGNALED(status) ? WTERMSIG(status) : 0);
}

int Wait(pid_t pid) {
  int status = 0;
  while (waitpid(pid, &status, 0) < 0)
    if (errno != EINTR) return 127;
  return ExitStatus(status);
}

// The study directory: created with our marker, or one we made before (resumed).
void PrepareStudyDir(const std::string& dir) {
  std::error_code ec;
  if (fs::exists(dir, ec)) {
    if (!fs::is_directory(dir)) throw InputError(dir, 0, "exists and is not a directory");
    if (!fs::exists(fs::path(dir) / kOutputMarker) && !fs::is_empty(dir))
      throw InputError(dir, 0,
                       "exists and camsonar did not make it (no " + std::string(kOutputMarker) +
                           "); give a new --out");
  }
  fs::create_directories(fs::path(dir) / "cells");
  fs::create_directories(fs::path(dir) / "runs");
  fs::create_directories(fs::path(dir) / "logs");
  std::ofstream(fs::path(dir) / kOutputMarker) << "camsonar study\n";
}

const StudyCell& FindCell(const std::vector<StudyCell>& cells, const std::string& id,
                          const std::string& spec) {
  for (const StudyCell& c : cells)
    if (c.id == id) return c;
  throw InputError(spec, 0, "the spec has no cell " + Excerpt(id));
}

// One cell: the run simulated under a lock (cells sharing it wait for the first), then track.
int RunCell(const StudySpec& spec, const StudyCell& cell, const std::string& dir,
            const std::string& exe) {
  if (CellComplete(spec, cell, dir)) {
    std::printf("cell %s: complete, skipped\n", cell.id.c_str());
    return 0;
  }
  const std::vector<std::string> simulate = SimulateArgs(spec, cell, dir);
  if (!simulate.empty()) {
    const std::string lock_path = dir + "/runs/" + cell.source.key + ".lock";
    const int fd = open(lock_path.c_str(), O_WRONLY | O_CREAT | O_CLOEXEC, 0644);
    if (fd < 0) throw InputError(lock_path, 0, "cannot open the run's lock");
    while (flock(fd, LOCK_EX) < 0 && errno == EINTR) {
    }
    int rc = 0;
    if (!fs::exists(CellRunDir(cell, dir) + "/run.yaml")) {
      std::printf("cell %s: %s\n", cell.id.c_str(), CommandLine(exe, simulate).c_str());
      std::fflush(stdout);
      rc = Wait(Start(exe, simulate, ""));
    }
    close(fd);
    if (rc != 0) {
      std::fprintf(stderr, "cell %s: simulate failed (exit %d)\n", cell.id.c_str(), rc);
      return rc;
    }
  }
  const std::vector<std::string> track = TrackArgs(spec, cell, dir);
  std::printf("cell %s: %s\n", cell.id.c_str(), CommandLine(exe, track).c_str());
  std::fflush(stdout);
  const int rc = Wait(Start(exe, track, ""));
  if (rc != 0) std::fprintf(stderr, "cell %s: track failed (exit %d)\n", cell.id.c_str(), rc);
  return rc;
}

std::string Clock(double s) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%ld:%02ld", static_cast<long>(s) / 60, static_cast<long>(s) % 60);
  return buf;
}

std::string LastLines(const std::string& path, int n) {
  std::ifstream in(path);
  std::vector<std::string> lines;
  std::string l;
  while (std::getline(in, l)) {
    lines.push_back(l.substr(0, 300));
    if (static_cast<int>(lines.size()) > n) lines.erase(lines.begin());
  }
  std::string out;
  for (const std::string& x : lines) out += "    " + x + "\n";
  return out;
}

}  // namespace

int RunStudy(const StudyCommandOptions& o) {
  if (o.spec.empty()) throw std::invalid_argument("--spec is required");
  if (o.out_dir.empty()) throw std::invalid_argument("--out is required");
  if ((o.plan ? 1 : 0) + (o.aggregate ? 1 : 0) + (o.cell.empty() ? 0 : 1) > 1)
    throw std::invalid_argument("--plan, --aggregate and --cell exclude each other");
  if (o.jobs < 1 || o.jobs > 1024) throw std::invalid_argument("--jobs must be 1..1024");
  const StudySpec spec = LoadStudySpec(o.spec);
  const std::vector<StudyCell> cells = StudyCells(spec);
  const std::string dir = fs::absolute(o.out_dir).lexically_normal().string();
  const std::string spec_path = fs::absolute(o.spec).lexically_normal().string();
  if (o.plan) {
    // One line per cell, each a complete command: what GNU parallel or a Slurm array runs.
    PrepareStudyDir(dir);
    for (const StudyCell& c : cells)
      std::printf("%s\n", CommandLine(o.executable, {"study", "--spec=" + spec_path, "--out=" + dir,
                                                     "--cell=" + c.id})
                              .c_str());
    return 0;
  }
  if (o.aggregate) {
    if (!fs::is_directory(dir)) throw InputError(dir, 0, "no such study directory");
    const StudyAggregate a = AggregateStudy(spec, dir);
    std::printf("%d of %d cells complete\n", a.complete, a.cells);
    for (const std::string& w : a.written) std::printf("wrote %s\n", w.c_str());
    return a.complete == a.cells ? 0 : 1;
  }
  PrepareStudyDir(dir);
  if (!o.cell.empty()) return RunCell(spec, FindCell(cells, o.cell, o.spec), dir, o.executable);

  // Every cell not yet complete, in --jobs worker processes; each runs `study --cell`, the same
  // command the plan writes, with its output in logs/ID.log.
  std::vector<const StudyCell*> todo;
  int skipped = 0;
  for (const StudyCell& c : cells) {
    if (CellComplete(spec, c, dir))
      ++skipped;
    else
      todo.push_back(&c);
  }
  std::fprintf(stderr, "study %s: %zu cells, %d complete already, %zu to run in %d job(s)\n",
               spec.name.c_str(), cells.size(), skipped, todo.size(), o.jobs);
  const auto start = std::chrono::steady_clock::now();
  std::map<pid_t, const StudyCell*> running;
  std::vector<std::string> failed;
  size_t next = 0, done = 0;
  auto args_of = [&](const StudyCell& c) {
    return std::vector<std::string>{"study", "--spec=" + spec_path, "--out=" + dir,
                                    "--cell=" + c.id};
  };
  while (next < todo.size() || !running.empty()) {
    while (next < todo.size() && static_cast<int>(running.size()) < o.jobs) {
      const StudyCell& c = *todo[next++];
      const std::string log = dir + "/logs/" + c.id + ".log";
      fs::remove(log);
      running[Start(o.executable, args_of(c), log)] = &c;
    }
    int status = 0;
    const pid_t pid = waitpid(-1, &status, 0);
    if (pid < 0) {
      if (errno == EINTR) continue;
      break;
    }
    const auto it = running.find(pid);
    if (it == running.end()) continue;
    const StudyCell& c = *it->second;
    running.erase(it);
    ++done;
    const int rc = ExitStatus(status);
    const std::string log = dir + "/logs/" + c.id + ".log";
    if (rc != 0) {
      failed.push_back(c.id);
      std::fprintf(stderr, "study: cell %s failed (exit %d): %s\n  its log, %s, ends:\n%s",
                   c.id.c_str(), rc, CommandLine(o.executable, args_of(c)).c_str(), log.c_str(),
                   LastLines(log, 5).c_str());
    }
    const double elapsed =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    const double left = elapsed / done * (todo.size() - done);
    std::fprintf(stderr, "study: %zu / %zu cells done%s, %s elapsed, about %s left\n",
                 done + skipped, cells.size(),
                 failed.empty() ? "" : (", " + std::to_string(failed.size()) + " failed").c_str(),
                 Clock(elapsed).c_str(), Clock(left).c_str());
  }
  const StudyAggregate a = AggregateStudy(spec, dir);
  std::ifstream table(dir + "/table1.md");
  std::printf("%s", std::string(std::istreambuf_iterator<char>(table), {}).c_str());
  for (const std::string& w : a.written) std::printf("wrote %s\n", w.c_str());
  if (!failed.empty()) {
    std::fprintf(stderr, "study: %zu of %zu cells failed:", failed.size(), cells.size());
    for (const std::string& f : failed) std::fprintf(stderr, " %s", f.c_str());
    std::fprintf(stderr, " (logs in %s/logs)\n", dir.c_str());
    return 1;
  }
  return 0;
}

}  // namespace camsonar
