#include "eval/study.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>
#include <opencv2/core.hpp>
#include <random>
#include <set>
#include <sstream>

#include "eval/estimator_metrics.h"
#include "eval/paper_table1.h"
#include "eval/plot.h"
#include "eval/track_report.h"
#include "eval/truth.h"
#include "io/csv.h"
#include "io/input_error.h"
#include "io/input_file.h"
#include "io/json_writer.h"
#include "io/output_guard.h"
#include "io/yaml_file.h"
#include "problems/motion_model.h"

namespace camsonar {
namespace fs = std::filesystem;

namespace {

class SpecReader {
 public:
  SpecReader(std::string path, std::string text) : path_(std::move(path)), text_(std::move(text)) {}
  InputError Fail(const std::string& key, const std::string& what,
                  const std::string& parent = "") const {
    const std::string name = parent.empty() ? key : parent + "." + key;
    return InputError(path_, YamlKeyLine(text_, key, parent), "field '" + name + "': " + what);
  }
  std::vector<std::string> Strings(const cv::FileNode& n, const std::string& key) const {
    std::vector<std::string> out;
    if (n.isString()) return {static_cast<std::string>(n)};
    if (!n.isSeq()) throw Fail(key, "must be a list of strings");
    if (n.size() > 10000) throw Fail(key, "more than 10000 entries");
    for (size_t i = 0; i < n.size(); ++i) {
      const cv::FileNode e = n[static_cast<int>(i)];
      if (e.isString()) {
        out.push_back(static_cast<std::string>(e));
      } else if (e.isInt() || e.isReal()) {
        char buf[64];
        std::snprintf(buf, sizeof buf, "%.10g", static_cast<double>(e));
        out.push_back(buf);
      } else {
        throw Fail(key, "entry " + std::to_string(i + 1) + " is not a string");
      }
      if (out.back().empty() || out.back().size() > 4096)
        throw Fail(key, "entry " + std::to_string(i + 1) + " is empty or longer than 4096");
    }
    if (out.empty()) throw Fail(key, "is empty: the grid would have no cells");
    std::set<std::string> seen;
    for (const std::string& s : out)
      if (!seen.insert(s).second) throw Fail(key, "'" + Excerpt(s) + "' appears twice");
    return out;
  }
  double Number(const cv::FileNode& n, const std::string& key, double lo, double hi) const {
    if (!n.isInt() && !n.isReal()) throw Fail(key, "is not a number");
    const double v = static_cast<double>(n);
    if (!std::isfinite(v) || v < lo || v > hi) {
      char buf[128];
      std::snprintf(buf, sizeof buf, "must be in [%g, %g]", lo, hi);
      throw Fail(key, buf);
    }
    return v;
  }
  const std::string& path() const { return path_; }

 private:
  std::string path_, text_;
};

std::string SensorsTag(const std::string& sensors) {
  if (sensors == "camera,sonar") return "camera+sonar";
  return sensors;
}

// Paper-style label of a (scene, sensor set) column: SI(C+U) for indoor with both.
std::string ColumnLabel(const std::string& scene, const std::string& sensors) {
  const std::string s = sensors == "camera,sonar" ? "C+U" : sensors == "camera" ? "C" : "U";
  if (scene == "indoor") return "SI(" + s + ")";
  if (scene == "outdoor") return "SO(" + s + ")";
  return scene + "(" + s + ")";
}

std::string Format(const char* fmt, double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, fmt, v);
  return buf;
}

// Canonical text of a varied option's value, checked.
std::string OptionValue(const SpecReader& r, const std::string& flag, const std::string& v) {
  auto number = [&](double lo, double hi) {
    char* end = nullptr;
    const double x = std::strtod(v.c_str(), &end);
    if (end == v.c_str() || *end != '\0' || !std::isfinite(x) || x < lo || x > hi) {
      char buf[160];
      std::snprintf(buf, sizeof buf, "'%s' is not a number in [%g, %g]", Excerpt(v).c_str(), lo,
                    hi);
      throw r.Fail(flag, buf, "vary");
    }
    return Format("%.10g", x);
  };
  if (flag == "lag_s") return number(0.05, 600);
  if (flag == "gate") return number(0, 0.999999);
  if (flag == "q") return number(1e-9, 1e3);
  if (flag == "vertical_q_ratio") return number(kMinVerticalQRatio, kMaxVerticalQRatio);
  const std::set<std::string> allowed =
      flag == "motion" ? std::set<std::string>{"random_walk", "constant_velocity"}
                       : std::set<std::string>{"none", "huber", "cauchy"};
  if (!allowed.count(v)) throw r.Fail(flag, "'" + Excerpt(v) + "' is not allowed", "vary");
  return v;
}

// A regular file at `p`; false (not an exception) for a name the file system refuses, e.g. one
// too long (found by tests/fuzz).
bool IsFile(const std::string& p) {
  std::error_code ec;
  return fs::is_regular_file(p, ec);
}

std::string Resolve(const std::string& spec_path, const std::string& p) {
  if (p.empty() || p[0] == '/') return p;
  std::error_code ec;
  const fs::path base = fs::absolute(spec_path, ec).parent_path();
  return (base / p).lexically_normal().string();
}

}  // namespace

StudySpec LoadStudySpec(const std::string& path) {
  cv::FileStorage fsr = OpenYaml(path, "study spec");
  std::string text;
  {
    std::ifstream in(path, std::ios::binary);
    text.assign(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  }
  const SpecReader r(path, text);
  const cv::FileNode root = fsr.root();
  static const std::set<std::string> known = {
      "name",     "scenes", "seeds",       "first_seed", "seed_count", "robot", "duration_s",
      "rendered", "runs",   "sensor_sets", "estimators", "vary",       "config"};
  for (const std::string& k : root.keys())
    if (!known.count(k)) throw r.Fail(k, "unknown field (docs/study.md lists them)");
  StudySpec s;
  s.path = path;
  auto str = [&](const char* key, std::string* v) {
    if (root[key].empty()) return;
    if (!root[key].isString()) throw r.Fail(key, "must be a string");
    *v = static_cast<std::string>(root[key]);
    if (v->empty() || v->size() > 4096) throw r.Fail(key, "is empty or longer than 4096");
  };
  str("name", &s.name);
  for (char c : s.name)
    if (!std::isalnum(static_cast<unsigned char>(c)) && c != '-' && c != '_' && c != '.')
      throw r.Fail("name", "may hold only letters, digits, '-', '_' and '.'");
  str("robot", &s.robot);
  if (s.robot != "static" && s.robot != "follow") throw r.Fail("robot", "must be static or follow");
  if (!root["duration_s"].empty())
    s.duration_s = r.Number(root["duration_s"], "duration_s", 1, 86400);
  if (!root["rendered"].empty()) {
    const double v = r.Number(root["rendered"], "rendered", 0, 1);
    if (v != 0 && v != 1) throw r.Fail("rendered", "must be 0 or 1");
    s.rendered = v == 1;
  }
  str("estimators", &s.estimators);
  {
    static const std::set<std::string> kinds = {"ekf", "rts", "fixed_lag", "batch"};
    std::stringstream in(s.estimators);
    std::string e;
    std::set<std::string> seen;
    while (std::getline(in, e, ','))
      if (!kinds.count(e) || !seen.insert(e).second)
        throw r.Fail("estimators",
                     "'" + Excerpt(e) + "': need distinct ekf, rts, fixed_lag, batch");
    if (seen.empty()) throw r.Fail("estimators", "is empty");
  }
  str("config", &s.config);
  if (!s.config.empty()) {
    s.config = Resolve(path, s.config);
    if (!IsFile(s.config)) throw r.Fail("config", "no such file: " + s.config);
  }
  if (!root["scenes"].empty()) {
    for (const std::string& scene : r.Strings(root["scenes"], "scenes")) {
      if (scene == "indoor" || scene == "outdoor" || scene == "indoor-hard" ||
          scene == "outdoor-hard") {  // the shipped scenes, by name
        s.scenes.push_back(scene);
        continue;
      }
      const std::string p = Resolve(path, scene);
      if (!IsFile(p))
        throw r.Fail("scenes", "'" + Excerpt(scene) +
                                   "' is neither a shipped scene (indoor, outdoor, indoor-hard, "
                                   "outdoor-hard) nor a file");
      s.scenes.push_back(p);
    }
  }
  const bool listed = !root["seeds"].empty(), counted = !root["seed_count"].empty();
  if (listed && counted) throw r.Fail("seed_count", "give seeds or seed_count, not both");
  if (!root["first_seed"].empty() && !counted) throw r.Fail("first_seed", "goes with seed_count");
  if (listed) {
    const cv::FileNode n = root["seeds"];
    if (!n.isSeq() || n.size() == 0) throw r.Fail("seeds", "must be a non-empty list of integers");
    if (n.size() > 10000) throw r.Fail("seeds", "more than 10000 entries");
    std::set<long> seen;
    for (size_t i = 0; i < n.size(); ++i) {
      const double v = r.Number(n[static_cast<int>(i)], "seeds", 0, 1e9);
      if (v != std::floor(v)) throw r.Fail("seeds", "must be whole numbers");
      if (!seen.insert(static_cast<long>(v)).second)
        throw r.Fail("seeds", Format("%.0f appears twice", v));
      s.seeds.push_back(static_cast<long>(v));
    }
  } else if (counted) {
    const double count = r.Number(root["seed_count"], "seed_count", 1, 10000);
    const double first =
        root["first_seed"].empty() ? 1 : r.Number(root["first_seed"], "first_seed", 0, 1e9);
    if (count != std::floor(count) || first != std::floor(first))
      throw r.Fail(counted ? "seed_count" : "first_seed", "must be a whole number");
    for (long i = 0; i < static_cast<long>(count); ++i)
      s.seeds.push_back(static_cast<long>(first) + i);
  }
  if (!s.scenes.empty() && s.seeds.empty())
    throw r.Fail("scenes", "simulated runs need seeds (seeds: [1, 2] or seed_count: 10)");
  if (s.scenes.empty() && !s.seeds.empty())
    throw r.Fail(listed ? "seeds" : "seed_count", "given without scenes");
  if (!root["runs"].empty()) {
    for (const std::string& run : r.Strings(root["runs"], "runs")) {
      const std::string p = Resolve(path, run);
      if (!IsFile(p + "/run.yaml"))
        throw r.Fail("runs", "'" + Excerpt(run) + "' is not a run directory (no run.yaml)");
      s.runs.push_back(p);
    }
  }
  if (s.scenes.empty() && s.runs.empty())
    throw InputError(path, 0, "the grid is empty: give scenes (with seeds) or runs");
  if (root["sensor_sets"].empty())
    throw InputError(path, 0,
                     "field 'sensor_sets': missing (e.g. [\"camera,sonar\", camera, sonar])");
  for (const std::string& set : r.Strings(root["sensor_sets"], "sensor_sets")) {
    bool camera = false, sonar = false;
    std::stringstream in(set);
    std::string item;
    while (std::getline(in, item, ',')) {
      if (item == "camera" && !camera) {
        camera = true;
      } else if (item == "sonar" && !sonar) {
        sonar = true;
      } else {
        throw r.Fail("sensor_sets",
                     "'" + Excerpt(set) + "': a set is camera, sonar or camera,sonar");
      }
    }
    const std::string canonical = camera && sonar ? "camera,sonar" : camera ? "camera" : "sonar";
    if (std::count(s.sensor_sets.begin(), s.sensor_sets.end(), canonical))
      throw r.Fail("sensor_sets", "'" + Excerpt(set) + "' appears twice");
    s.sensor_sets.push_back(canonical);
  }
  if (!root["vary"].empty()) {
    const cv::FileNode v = root["vary"];
    if (!v.isMap()) throw r.Fail("vary", "must be a mapping of option: [values]");
    static const std::set<std::string> flags = {"lag_s", "motion", "loss",
                                                "gate",  "q",      "vertical_q_ratio"};
    for (const std::string& k : v.keys()) {
      if (!flags.count(k))
        throw r.Fail(k, "unknown option (lag_s, motion, loss, gate, q or vertical_q_ratio)",
                     "vary");
      StudyOption o;
      o.flag = k;
      const cv::FileNode n = v[k];
      if (!n.isSeq() || n.size() == 0)
        throw r.Fail(k, "must be a non-empty list of values", "vary");
      if (n.size() > 1000) throw r.Fail(k, "more than 1000 values", "vary");
      std::set<std::string> seen;
      for (size_t i = 0; i < n.size(); ++i) {
        const cv::FileNode e = n[static_cast<int>(i)];
        std::string text;
        if (e.isString()) {
          text = static_cast<std::string>(e);
        } else if (e.isInt() || e.isReal()) {
          text = Format("%.10g", static_cast<double>(e));
        } else {
          throw r.Fail(k, "values must be numbers or names", "vary");
        }
        const std::string value = OptionValue(r, k, text);
        if (!seen.insert(value).second) throw r.Fail(k, "'" + value + "' appears twice", "vary");
        o.values.push_back(value);
      }
      s.vary.push_back(o);
    }
  }
  double cells = static_cast<double>(s.scenes.size() * s.seeds.size() + s.runs.size()) *
                 static_cast<double>(s.sensor_sets.size());
  for (const StudyOption& o : s.vary) cells *= static_cast<double>(o.values.size());
  if (cells > 100000)
    throw InputError(path, 0, Format("the grid has %.0f cells; at most 100000", cells));
  // Run keys must be distinct directory names.
  std::set<std::string> keys;
  for (const StudyCell& c : StudyCells(s))
    if (!keys.insert(c.id).second)
      throw InputError(path, 0,
                       "two cells would share the name " + c.id +
                           " (scene files or runs with the same file name)");
  return s;
}

std::vector<StudyCell> StudyCells(const StudySpec& spec) {
  std::vector<StudyRunSource> sources;
  for (const std::string& scene : spec.scenes) {
    const std::string name = fs::path(scene).stem().string();
    for (long seed : spec.seeds) {
      StudyRunSource src;
      char buf[64];
      std::snprintf(buf, sizeof buf, "-seed%02ld-%s-%gs%s", seed, spec.robot.c_str(),
                    spec.duration_s, spec.rendered ? "" : "-mo");
      src.key = name + buf;
      src.scene = scene;
      src.seed = seed;
      sources.push_back(src);
    }
  }
  for (const std::string& run : spec.runs) {
    StudyRunSource src;
    src.key = "run-" + fs::path(run).lexically_normal().filename().string();
    if (src.key == "run-") src.key = "run-" + fs::path(run).parent_path().filename().string();
    src.run_dir = run;
    sources.push_back(src);
  }
  // Every combination of the varied options, the first option outermost.
  std::vector<std::vector<std::pair<std::string, std::string>>> combos(1);
  for (const StudyOption& o : spec.vary) {
    std::vector<std::vector<std::pair<std::string, std::string>>> next;
    for (const auto& c : combos)
      for (const std::string& v : o.values) {
        next.push_back(c);
        next.back().emplace_back(o.flag, v);
      }
    combos = next;
  }
  std::vector<StudyCell> cells;
  for (const std::string& sensors : spec.sensor_sets)
    for (const auto& combo : combos)
      for (const StudyRunSource& src : sources) {
        StudyCell c;
        c.source = src;
        c.sensors = sensors;
        c.options = combo;
        c.id = src.key + "." + SensorsTag(sensors);
        for (const auto& [flag, value] : combo) c.id += "." + flag + "=" + value;
        cells.push_back(c);
      }
  return cells;
}

std::string CellRunDir(const StudyCell& cell, const std::string& study_dir) {
  if (!cell.source.run_dir.empty()) return cell.source.run_dir;
  return study_dir + "/runs/" + cell.source.key;
}

std::string CellOutDir(const StudyCell& cell, const std::string& study_dir) {
  return study_dir + "/cells/" + cell.id;
}

std::vector<std::string> SimulateArgs(const StudySpec& spec, const StudyCell& cell,
                                      const std::string& study_dir) {
  if (!cell.source.run_dir.empty()) return {};
  std::vector<std::string> a = {
      "simulate", "--scene=" + cell.source.scene, "--seed=" + std::to_string(cell.source.seed),
      "--duration_s=" + Format("%.10g", spec.duration_s), "--robot=" + spec.robot};
  if (!spec.rendered) a.push_back("--measurements_only");
  // A following robot steers on an EKF: it takes the same options as the tracks.
  if (!spec.config.empty()) a.push_back("--config=" + spec.config);
  a.push_back("--out=" + CellRunDir(cell, study_dir));
  return a;
}

std::vector<std::string> TrackArgs(const StudySpec& spec, const StudyCell& cell,
                                   const std::string& study_dir) {
  std::vector<std::string> a = {"track", "--run=" + CellRunDir(cell, study_dir),
                                "--sensors=" + cell.sensors, "--estimators=" + spec.estimators};
  if (!spec.config.empty()) a.push_back("--config=" + spec.config);
  for (const auto& [flag, value] : cell.options) a.push_back("--" + flag + "=" + value);
  a.push_back("--out=" + CellOutDir(cell, study_dir));
  return a;
}

std::string ShellQuote(const std::string& w) {
  if (!w.empty() && w.find_first_not_of("abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ"
                                        "0123456789-_=./,:+@%") == std::string::npos)
    return w;
  std::string out = "'";
  for (char c : w) out += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return out + "'";
}

namespace {

struct EstimatorErrors {
  std::array<double, 3> mae{}, rmse{}, clock_mae{};  // clock_mae: on the truth's clock
  double nees = 0, time_s = 0;
  long evaluated = 0;
};
using CellErrors = std::map<std::string, EstimatorErrors>;  // by estimator

// errors.csv of a cell's track output; empty when it is missing or unreadable.
CellErrors ReadCellErrors(const std::string& dir) {
  CellErrors out;
  const std::string path = dir + "/errors.csv";
  if (!IsFile(path)) return out;
  try {
    const std::vector<std::string>& h = ErrorsCsvHeader();
    for (const CsvRow& row : ReadCsv(path, h)) {
      EstimatorErrors e;
      e.evaluated = static_cast<long>(ParseCsvNumber(path, row, 1, h));
      for (int k = 0; k < 3; ++k) {
        e.mae[k] = ParseCsvNumber(path, row, 2 + k, h, true);
        e.rmse[k] = ParseCsvNumber(path, row, 5 + k, h, true);
      }
      e.nees = ParseCsvNumber(path, row, 8, h, true);
      e.time_s = ParseCsvNumber(path, row, 12, h, true);
      for (int k = 0; k < 3; ++k) e.clock_mae[k] = ParseCsvNumber(path, row, 14 + k, h, true);
      out[row.fields[0]] = e;
    }
  } catch (const InputError&) {
    return {};
  }
  return out;
}

std::vector<std::string> EstimatorList(const StudySpec& spec) {
  std::vector<std::string> out;
  std::stringstream in(spec.estimators);
  std::string e;
  // The paper's EKF first, then the smoothers in a fixed order.
  std::set<std::string> given;
  while (std::getline(in, e, ',')) given.insert(e);
  for (const char* k : {"ekf", "rts", "fixed_lag", "batch"})
    if (given.count(k)) out.push_back(k);
  return out;
}

bool Complete(const StudySpec& spec, const CellErrors& e) {
  if (e.empty()) return false;
  for (const std::string& k : EstimatorList(spec))
    if (!e.count(k)) return false;
  return true;
}

struct Stats {
  double mean = std::nan(""), sd = std::nan("");
  size_t n = 0;
};
Stats MeanSd(const std::vector<double>& v) {
  Stats s;
  std::vector<double> f;
  for (double x : v)
    if (std::isfinite(x)) f.push_back(x);
  s.n = f.size();
  if (f.empty()) return s;
  double sum = 0;
  for (double x : f) sum += x;
  s.mean = sum / f.size();
  if (f.size() > 1) {
    double ss = 0;
    for (double x : f) ss += (x - s.mean) * (x - s.mean);
    s.sd = std::sqrt(ss / (f.size() - 1));
  }
  return s;
}

// Two-sided exact sign test: P(a split at least as uneven as wins:losses), ties dropped.
double SignTestP(int wins, int losses) {
  const int n = wins + losses;
  if (n == 0) return 1;
  const int k = std::min(wins, losses);
  double p = 0, c = 1;  // C(n, i) / 2^n, built up without overflow
  for (int i = 0; i < n; ++i) c *= 0.5;
  for (int i = 0; i <= k; ++i) {
    p += c;
    c = c * (n - i) / (i + 1);
  }
  return std::min(1.0, 2 * p);
}

// 95% percentile interval of the mean of `d` by a paired bootstrap: 10000 resamples, a fixed
// seed, so the same differences always give the same interval.
std::pair<double, double> BootstrapInterval(const std::vector<double>& d) {
  if (d.size() < 2) return {std::nan(""), std::nan("")};
  std::mt19937_64 gen(20161201);
  std::vector<double> means(10000);
  for (double& m : means) {
    double sum = 0;
    for (size_t i = 0; i < d.size(); ++i) sum += d[gen() % d.size()];
    m = sum / d.size();
  }
  std::sort(means.begin(), means.end());
  return {means[249], means[9749]};
}

// The cells that share everything but the run's seed: one table column, or one row of a
// comparison.
struct Group {
  std::string scene;  // indoor, outdoor, a scene file's stem, or "recorded"
  std::string sensors;
  std::string variant;  // the varied options, "" when none
  std::vector<std::pair<std::string, std::string>> options;
  std::vector<std::string> sample_keys;            // seed or run key, in cell order
  std::vector<CellErrors> errors;                  // complete cells only, aligned with sample_keys
  std::vector<std::string> out_dirs, truth_paths;  // aligned with sample_keys
};

// A baseline without sensors: the truth's first position held for the whole run, scored on
// the truth's clock, per axis, the mean over the group's runs; NaN without truth.
std::array<double, 3> HeldStartErrors(const Group& g) {
  std::array<double, 3> sum{};
  int runs = 0;
  for (const std::string& path : g.truth_paths) {
    if (!IsFile(path)) continue;
    std::vector<TruthSample> samples;
    try {
      samples = ReadTruthCsv(path);
    } catch (const InputError&) {
      continue;
    }
    if (samples.empty() || !samples[0].position.allFinite()) continue;
    TruthClockScore clock(samples);
    clock.AddEstimate(samples[0].t, samples[0].position);
    clock.Finish();
    for (int k = 0; k < 3; ++k) sum[k] += clock.mae()[k];
    ++runs;
  }
  for (double& v : sum) v = runs ? v / runs : std::nan("");
  return sum;
}

// t, x, y, z of a track output's trajectory; empty when it is missing or unreadable.
std::vector<std::array<double, 4>> ReadTrajectory(const std::string& path) {
  std::vector<std::array<double, 4>> out;
  if (!IsFile(path)) return out;
  try {
    const std::vector<std::string>& h = TrajectoryCsvHeader();
    for (const CsvRow& row : ReadCsv(path, h))
      out.push_back({ParseCsvNumber(path, row, 0, h), ParseCsvNumber(path, row, 1, h),
                     ParseCsvNumber(path, row, 2, h), ParseCsvNumber(path, row, 3, h)});
  } catch (const InputError&) {
    return {};
  }
  return out;
}

// Fused against a single sensor at the single sensor's own instants: at each of its estimates,
// its error and that of the estimate fused holds then (its latest at or before), per axis, the
// mean over runs of the per-run means. Scored as emitted, a sonar-only track counts only its
// fixes while a fused one counts every camera frame between them too; this asks whether
// fusing helped at the instants the single sensor chose. NaN without runs to pair.
struct AtInstants {
  std::array<double, 3> fused{}, single{};
  int runs = 0;
};
AtInstants AtSingleInstants(const Group& fused, const Group& single, const std::string& est) {
  AtInstants a;
  for (size_t i = 0; i < fused.sample_keys.size(); ++i)
    for (size_t j = 0; j < single.sample_keys.size(); ++j) {
      if (single.sample_keys[j] != fused.sample_keys[i] || !IsFile(fused.truth_paths[i])) continue;
      const auto f = ReadTrajectory(fused.out_dirs[i] + "/" + est + ".csv");
      const auto o = ReadTrajectory(single.out_dirs[j] + "/" + est + ".csv");
      std::vector<TruthSample> samples;
      try {
        samples = ReadTruthCsv(fused.truth_paths[i]);
      } catch (const InputError&) {
        continue;
      }
      const TruthTrack truth(samples);
      std::array<double, 3> ef{}, eo{};
      long n = 0;
      size_t held = 0;
      for (const auto& e : o) {
        while (held + 1 < f.size() && f[held + 1][0] <= e[0]) ++held;
        const Eigen::Vector3d p = truth.At(e[0]);
        if (f.empty() || f[held][0] > e[0] || !p.allFinite()) continue;
        for (int k = 0; k < 3; ++k) {
          ef[k] += std::abs(f[held][k + 1] - p[k]);
          eo[k] += std::abs(e[k + 1] - p[k]);
        }
        ++n;
      }
      if (n == 0) continue;
      for (int k = 0; k < 3; ++k) {
        a.fused[k] += ef[k] / n;
        a.single[k] += eo[k] / n;
      }
      ++a.runs;
    }
  for (int k = 0; k < 3; ++k) {
    a.fused[k] = a.runs ? a.fused[k] / a.runs : std::nan("");
    a.single[k] = a.runs ? a.single[k] / a.runs : std::nan("");
  }
  return a;
}

std::string VariantName(const StudyCell& c) {
  std::string v;
  for (const auto& [flag, value] : c.options) v += (v.empty() ? "" : ", ") + flag + " = " + value;
  return v;
}

std::string SceneName(const StudyCell& c) {
  return c.source.run_dir.empty() ? fs::path(c.source.scene).stem().string() : "recorded";
}

std::string MeanSdText(const Stats& s) {
  if (s.n == 0) return "–";
  std::string t = Format("%.3f", s.mean);
  if (s.n > 1) t += " ± " + Format("%.3f", s.sd);
  return t;
}

const PaperTableRow* PaperColumn(const std::string& label) {
  for (const PaperTableRow& r : PaperTable1())
    if (label == r.setting) return &r;
  return nullptr;
}

void WriteAtomically(const std::string& path, const std::string& text) {
  const std::string tmp = FreshPathBeside(path);
  {
    std::ofstream out(tmp, std::ios::binary);
    out << text;
    if (!out.flush()) {
      fs::remove(tmp);
      throw InputError(path, 0, "cannot write");
    }
  }
  fs::rename(tmp, path);
}

const char* kAxes[3] = {"x", "y", "z"};

}  // namespace

bool CellComplete(const StudySpec& spec, const StudyCell& cell, const std::string& study_dir) {
  return Complete(spec, ReadCellErrors(CellOutDir(cell, study_dir)));
}

StudyAggregate AggregateStudy(const StudySpec& spec, const std::string& study_dir) {
  const std::vector<StudyCell> cells = StudyCells(spec);
  const std::vector<std::string> estimators = EstimatorList(spec);
  StudyAggregate a;
  a.cells = static_cast<int>(cells.size());
  // Groups in a fixed order: variants in grid order, then the paper's columns, then the rest.
  std::vector<Group> groups;
  std::map<std::string, size_t> index;
  std::vector<CellErrors> all(cells.size());
  for (size_t i = 0; i < cells.size(); ++i) {
    const StudyCell& c = cells[i];
    all[i] = ReadCellErrors(CellOutDir(c, study_dir));
    const bool ok = Complete(spec, all[i]);
    if (ok) {
      ++a.complete;
    } else {
      a.missing.push_back(c.id);
    }
    const std::string key = VariantName(c) + "|" + SceneName(c) + "|" + c.sensors;
    if (!index.count(key)) {
      index[key] = groups.size();
      groups.push_back({SceneName(c), c.sensors, VariantName(c), c.options, {}, {}, {}, {}});
    }
    if (ok) {
      Group& g = groups[index[key]];
      g.sample_keys.push_back(c.source.run_dir.empty() ? std::to_string(c.source.seed)
                                                       : c.source.key);
      g.errors.push_back(all[i]);
      g.out_dirs.push_back(CellOutDir(c, study_dir));
      g.truth_paths.push_back(CellRunDir(c, study_dir) + "/truth.csv");
    }
  }
  std::vector<std::string> variants;
  for (const Group& g : groups)
    if (std::find(variants.begin(), variants.end(), g.variant) == variants.end())
      variants.push_back(g.variant);
  auto column_order = [](const Group& g) {
    static const std::vector<std::string> paper = {"SI(C+U)", "SO(C+U)", "SO(C)", "SO(U)"};
    const auto it = std::find(paper.begin(), paper.end(), ColumnLabel(g.scene, g.sensors));
    return it == paper.end() ? paper.size() : static_cast<size_t>(it - paper.begin());
  };
  auto columns_of = [&](const std::string& variant) {
    std::vector<const Group*> cols;
    for (const Group& g : groups)
      if (g.variant == variant) cols.push_back(&g);
    std::stable_sort(cols.begin(), cols.end(), [&](const Group* x, const Group* y) {
      return column_order(*x) < column_order(*y);
    });
    return cols;
  };
  // Per run, one estimator's error on one axis, as emitted or on the truth's clock.
  auto values = [](const Group& g, const std::string& est, int axis, bool clock = false) {
    std::vector<double> v;
    for (const CellErrors& e : g.errors)
      v.push_back(clock ? e.at(est).clock_mae[axis] : e.at(est).mae[axis]);
    return v;
  };
  auto mean_of = [&](const Group& g, const std::string& est, int axis, bool clock) {
    return MeanSd(values(g, est, axis, clock)).mean;
  };

  // table1.md
  std::ostringstream t;
  t << "# " << spec.name << ": mean absolute error per axis (m), mean ± sd over seeds\n\n";
  t << "Spec `" << fs::path(spec.path).filename().string() << "`; " << a.complete << " of "
    << a.cells << " cells complete. ";
  if (!spec.scenes.empty())
    t << Format("%.10g", spec.duration_s) << " s "
      << (spec.rendered ? "rendered" : "measurements-only") << " runs, robot " << spec.robot << ", "
      << spec.seeds.size() << " seeds. ";
  t << "Columns as the paper's Table 1 (S: simulation, I: indoor, O: outdoor; C: camera, U: "
       "ultrasound); the paper's figure in brackets where it has one.\n";
  if (!a.missing.empty()) {
    t << "\nMissing cells (not in the figures):";
    for (const std::string& m : a.missing) t << " " << m;
    t << "\n";
  }
  t << "\nEach cell is scored twice: over the estimates it emitted (the paper's Table 1 beside "
       "it), and on the truth's clock, every truth sample against the estimate held at its time "
       "(docs/estimators.md). The sensor sets of one run share its truth samples, so the second "
       "compares them like with like; the first scores a sonar-only track only at its fixes and "
       "a camera-only one only while the tracker holds the person.\n";
  for (const std::string& variant : variants) {
    const std::vector<const Group*> cols = columns_of(variant);
    for (const std::string& est : estimators) {
      t << "\n## " << est << (variant.empty() ? "" : " (" + variant + ")") << "\n\n| axis |";
      for (const Group* g : cols) t << " " << ColumnLabel(g->scene, g->sensors) << " |";
      t << "\n|---|";
      for (size_t i = 0; i < cols.size(); ++i) t << "---|";
      t << "\n";
      for (int k = 0; k < 3; ++k) {
        t << "| " << kAxes[k] << " (m) |";
        for (const Group* g : cols) {
          t << " " << MeanSdText(MeanSd(values(*g, est, k)));
          if (const PaperTableRow* p = PaperColumn(ColumnLabel(g->scene, g->sensors)))
            t << " (" << Format("%.3f", p->mae_m[k]) << ")";
          t << " |";
        }
        t << "\n";
      }
      for (int k = 0; k < 3; ++k) {
        t << "| " << kAxes[k] << ", truth's clock (m) |";
        for (const Group* g : cols)
          t << " " << MeanSdText(MeanSd(values(*g, est, k, true))) << " |";
        t << "\n";
      }
      t << "| seeds |";
      for (const Group* g : cols) t << " " << g->errors.size() << " |";
      t << "\n";
    }
    // The paper's pattern, per estimator and scene with all three sensor sets.
    t << "\n### The paper's pattern" << (variant.empty() ? "" : " (" + variant + ")") << "\n\n";
    bool any = false;
    for (const Group* fused : cols) {
      if (fused->sensors != "camera,sonar" || fused->errors.empty()) continue;
      const Group *camera = nullptr, *sonar = nullptr;
      for (const Group* g : cols)
        if (g->scene == fused->scene && !g->errors.empty()) {
          if (g->sensors == "camera") camera = g;
          if (g->sensors == "sonar") sonar = g;
        }
      for (const std::string& est : estimators) {
        std::string line = "* " + fused->scene + ", " + est + ": ";
        if (camera && sonar) {
          // Where fused does not beat a single sensor; on the truth's clock with the margin and
          // how many runs fused wins, runs paired by their source (they share the truth).
          std::map<const Group*, AtInstants> at_instants;  // read once per single sensor
          auto shortfalls = [&](bool clock) {
            std::string worse;
            for (int k = 0; k < 3; ++k)
              for (const Group* single : {camera, sonar}) {
                const double f = mean_of(*fused, est, k, clock);
                const double o = mean_of(*single, est, k, clock);
                if (f < o) continue;
                const char* name = single == camera ? "camera" : "sonar";
                if (!clock) {
                  if (!at_instants.count(single))
                    at_instants[single] = AtSingleInstants(*fused, *single, est);
                  const AtInstants& at = at_instants[single];
                  worse += std::string(" ") + kAxes[k] + " (" + name;
                  if (at.runs > 0)
                    worse += std::string("; at ") + name + "-only's own instants fused " +
                             Format("%.3f", at.fused[k]) + " against " +
                             Format("%.3f", at.single[k]);
                  worse += ")";
                  continue;
                }
                int wins = 0, paired = 0;
                for (size_t i = 0; i < fused->errors.size(); ++i)
                  for (size_t j = 0; j < single->errors.size(); ++j) {
                    if (single->sample_keys[j] != fused->sample_keys[i]) continue;
                    const double a = fused->errors[i].at(est).clock_mae[k];
                    const double b = single->errors[j].at(est).clock_mae[k];
                    if (!std::isfinite(a) || !std::isfinite(b)) continue;
                    ++paired;
                    wins += a < b;
                  }
                worse += std::string(" ") + kAxes[k] + " (" + name + ": " + Format("%.3f", f) +
                         " against " + Format("%.3f", o) + ", fused lower in " +
                         std::to_string(wins) + " of " + std::to_string(paired) + " runs)";
              }
            return worse.empty()
                       ? std::string("fused beats camera-only and sonar-only on every axis")
                       : "fused does **not** beat on" + worse;
          };
          line +=
              "as emitted, " + shortfalls(false) + "; on the truth's clock, " + shortfalls(true);
          // Where each single sensor fails: its largest error (the paper: camera-only's x,
          // the range it cannot see; sonar-only's z, the height the receiver line cannot).
          auto failing = [&](const Group* g) {
            int worst = 0;
            for (int k = 1; k < 3; ++k)
              if (MeanSd(values(*g, est, k)).mean > MeanSd(values(*g, est, worst)).mean) worst = k;
            return worst;
          };
          line += std::string("; camera-only's largest error is on ") + kAxes[failing(camera)] +
                  " (paper: x), sonar-only's on " + kAxes[failing(sonar)] + " (paper: z)";
        } else {
          line += "camera-only or sonar-only cells missing";
        }
        if (const PaperTableRow* p = PaperColumn(ColumnLabel(fused->scene, fused->sensors))) {
          std::string above;
          for (int k = 0; k < 3; ++k)
            if (!(MeanSd(values(*fused, est, k)).mean <= p->mae_m[k]))
              above += std::string(" ") + kAxes[k];
          line += above.empty() ? "; at or below the paper's fused error on every axis"
                                : "; above the paper's fused error on" + above;
        }
        t << line << "\n";
        any = true;
      }
      const std::array<double, 3> still = HeldStartErrors(*fused);
      if (std::isfinite(still[0]))
        t << "* " << fused->scene << ", no sensor (the truth's first position held throughout), on "
          << "the truth's clock: " << Format("%.3f", still[0]) << " / " << Format("%.3f", still[1])
          << " / " << Format("%.3f", still[2])
          << " m (an estimator not below it on an axis does no better there than not measuring)\n";
    }
    if (!any) t << "No scene has a complete fused cell.\n";
  }
  WriteAtomically(study_dir + "/table1.md", t.str());
  a.written.push_back(study_dir + "/table1.md");

  // ekf_vs_smoothers.md: paired differences over seeds (smoother - EKF).
  if (std::count(estimators.begin(), estimators.end(), "ekf") && estimators.size() > 1) {
    std::ostringstream c;
    c << "# " << spec.name
      << ": smoothers against the EKF, paired over seeds\n\n"
         "Per axis: the mean absolute error of each, their mean paired difference (smoother − "
         "EKF, m; negative: the smoother is better), its 95% interval by a paired bootstrap "
         "(10,000 resamples of the seeds, fixed seed) and an exact two-sided sign test (seeds "
         "where the smoother is better : worse, p).\n";
    for (const std::string& variant : variants) {
      for (const Group* g : columns_of(variant)) {
        if (g->errors.empty()) continue;
        c << "\n## " << ColumnLabel(g->scene, g->sensors)
          << (variant.empty() ? "" : " (" + variant + ")") << ", " << g->errors.size()
          << " seeds\n\n| smoother | axis | EKF | smoother | difference | 95% interval | better : "
             "worse | sign test p |\n|---|---|---|---|---|---|---|---|\n";
        for (const std::string& est : estimators) {
          if (est == "ekf") continue;
          for (int k = 0; k < 3; ++k) {
            const std::vector<double> e = values(*g, "ekf", k), s = values(*g, est, k);
            std::vector<double> d;
            int better = 0, worse = 0;
            for (size_t i = 0; i < e.size(); ++i) {
              if (!std::isfinite(e[i]) || !std::isfinite(s[i])) continue;
              d.push_back(s[i] - e[i]);
              if (s[i] < e[i]) ++better;
              if (s[i] > e[i]) ++worse;
            }
            const auto [lo, hi] = BootstrapInterval(d);
            c << "| " << est << " | " << kAxes[k] << " | " << Format("%.4f", MeanSd(e).mean)
              << " | " << Format("%.4f", MeanSd(s).mean) << " | " << Format("%+.4f", MeanSd(d).mean)
              << " | " << (std::isfinite(lo) ? Format("[%+.4f, ", lo) + Format("%+.4f]", hi) : "–")
              << " | " << better << " : " << worse << " | "
              << Format("%.3g", SignTestP(better, worse)) << " |\n";
          }
        }
      }
    }
    WriteAtomically(study_dir + "/ekf_vs_smoothers.md", c.str());
    a.written.push_back(study_dir + "/ekf_vs_smoothers.md");
  }

  // study.json: every cell, its parameters and its figures.
  JsonWriter j;
  j.Begin().String("name", spec.name).String("spec", spec.path);
  j.Number("cells", a.cells).Number("complete", a.complete);
  j.Begin("cell");
  for (size_t i = 0; i < cells.size(); ++i) {
    const StudyCell& cell = cells[i];
    j.Begin(cell.id);
    j.String("run", cell.source.key).String("scene", SceneName(cell));
    if (cell.source.run_dir.empty()) j.Number("seed", static_cast<double>(cell.source.seed));
    j.String("sensors", cell.sensors);
    for (const auto& [flag, value] : cell.options) j.String(flag, value);
    j.String("complete", Complete(spec, all[i]) ? "yes" : "no");
    for (const auto& [est, e] : all[i]) {
      j.Begin(est);
      j.Begin("mean_abs_error_m")
          .Number("x", e.mae[0])
          .Number("y", e.mae[1])
          .Number("z", e.mae[2])
          .End();
      j.Begin("rmse_m").Number("x", e.rmse[0]).Number("y", e.rmse[1]).Number("z", e.rmse[2]).End();
      j.Begin("truth_clock_mean_abs_error_m")
          .Number("x", e.clock_mae[0])
          .Number("y", e.clock_mae[1])
          .Number("z", e.clock_mae[2])
          .End();
      j.Number("nees_mean", e.nees).Number("evaluated", e.evaluated).Number("time_s", e.time_s);
      j.End();
    }
    j.End();
  }
  j.End().End();
  WriteAtomically(study_dir + "/study.json", j.str() + "\n");
  a.written.push_back(study_dir + "/study.json");

  // Box plots: error per axis by estimator, one box group per column.
  static const cv::Scalar kColours[4] = {cv::Scalar(40, 40, 200), cv::Scalar(200, 120, 0),
                                         cv::Scalar(0, 150, 0), cv::Scalar(150, 0, 150)};
  std::vector<cv::Mat> panels;
  for (const std::string& variant : variants) {
    for (int k = 0; k < 3; ++k) {
      std::vector<BoxGroup> box_groups;
      for (const Group* g : columns_of(variant)) {
        BoxGroup bg;
        bg.label = ColumnLabel(g->scene, g->sensors);
        for (size_t e = 0; e < estimators.size(); ++e)
          bg.boxes.push_back({estimators[e], kColours[e % 4], values(*g, estimators[e], k)});
        box_groups.push_back(bg);
      }
      panels.push_back(BoxPlotPanel(std::string("mean absolute error, ") + kAxes[k] +
                                        (variant.empty() ? "" : " (" + variant + ")"),
                                    "m", box_groups));
    }
  }
  if (!panels.empty()) {
    WritePanels(panels, study_dir + "/boxplots.png");
    a.written.push_back(study_dir + "/boxplots.png");
  }
  // Lag against error for the fixed-lag smoother, when the lag is varied (other options fixed
  // at their first value).
  const auto lag = std::find_if(spec.vary.begin(), spec.vary.end(),
                                [](const StudyOption& o) { return o.flag == "lag_s"; });
  if (lag != spec.vary.end() && std::count(estimators.begin(), estimators.end(), "fixed_lag")) {
    std::vector<cv::Mat> lag_panels;
    std::map<std::string, std::array<Series, 3>> by_column;  // column label -> per-axis series
    std::vector<std::string> order;
    for (const Group& g : groups) {
      // The lag's value, and the other varied options at their first values.
      double lag_value = std::nan("");
      bool others_first = true;
      for (size_t i = 0; i < g.options.size(); ++i) {
        if (g.options[i].first == "lag_s")
          lag_value = std::atof(g.options[i].second.c_str());
        else if (g.options[i].second != spec.vary[i].values.front())
          others_first = false;
      }
      if (!others_first || g.errors.empty()) continue;
      const std::string label = ColumnLabel(g.scene, g.sensors);
      if (!by_column.count(label)) order.push_back(label);
      for (int k = 0; k < 3; ++k) {
        Series& s = by_column[label][k];
        s.label = label;
        s.t.push_back(lag_value);
        s.y.push_back(MeanSd(values(g, "fixed_lag", k)).mean);
      }
    }
    for (int k = 0; k < 3; ++k) {
      std::vector<Series> series;
      for (size_t i = 0; i < order.size(); ++i) {
        Series s = by_column[order[i]][k];
        s.colour = kColours[i % 4];
        series.push_back(s);
      }
      lag_panels.push_back(PlotPanel(
          std::string("fixed-lag smoother: mean absolute error, ") + kAxes[k] + " against the lag",
          "m", series, 1200, 300, "%.1f s"));
    }
    WritePanels(lag_panels, study_dir + "/lag_vs_error.png");
    a.written.push_back(study_dir + "/lag_vs_error.png");
  }
  // One trajectory in the style of the paper's Fig. 5 (truth and estimates per axis): the track
  // output's own plot of the first complete SO(C+U) cell, else of the first complete cell.
  const StudyCell* shown = nullptr;
  for (int pass = 0; pass < 2 && !shown; ++pass)
    for (size_t i = 0; i < cells.size() && !shown; ++i)
      if (Complete(spec, all[i]) &&
          (pass == 1 || ColumnLabel(SceneName(cells[i]), cells[i].sensors) == "SO(C+U)") &&
          fs::exists(CellOutDir(cells[i], study_dir) + "/positions.png"))
        shown = &cells[i];
  if (shown) {
    const std::string tmp = FreshPathBeside(study_dir + "/trajectory.png");
    fs::copy_file(CellOutDir(*shown, study_dir) + "/positions.png", tmp);
    fs::rename(tmp, study_dir + "/trajectory.png");
    a.written.push_back(study_dir + "/trajectory.png (cell " + shown->id + ")");
  }
  return a;
}

}  // namespace camsonar
