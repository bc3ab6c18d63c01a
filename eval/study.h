// Studies: a grid of independent cells (run source x sensor set x varied options), each one
// `camsonar simulate` (or an existing run) and one `camsonar track`, and the tables built from
// whatever cell outputs exist. The spec format is docs/study.md; running the cells (in worker
// processes, or through GNU parallel or Slurm from the plan) is the CLI's business.
#pragma once

#include <array>
#include <map>
#include <string>
#include <vector>

namespace camsonar {

// One option varied over the grid: its `camsonar track` flag and the values it takes.
struct StudyOption {
  std::string flag;  // lag_s, motion, loss, gate or q
  std::vector<std::string> values;
};

struct StudySpec {
  std::string path;  // the spec file, for messages
  std::string name = "study";
  // Simulated runs: every scene x seed (robot, duration and rendering shared) ...
  std::vector<std::string> scenes;
  std::vector<long> seeds;
  std::string robot = "follow";
  double duration_s = 60;
  bool rendered = true;  // false: --measurements_only
  // ... and/or existing run directories (recorded runs), tracked as they are.
  std::vector<std::string> runs;
  std::vector<std::string> sensor_sets;  // e.g. "camera,sonar", "camera", "sonar"
  std::string estimators = "ekf,rts,fixed_lag,batch";
  std::vector<StudyOption> vary;
  std::string config;  // optional --config file given to every track
};

// Reads and checks a spec: unknown keys, an empty grid, bad values and repeated entries are
// InputErrors naming the file and the line of the offending key.
StudySpec LoadStudySpec(const std::string& path);

// Where one cell's run comes from.
struct StudyRunSource {
  std::string key;    // e.g. indoor-seed01 (a directory name under DIR/runs for simulated ones)
  std::string scene;  // simulated: scene name or file, "" for an existing run
  long seed = 0;
  std::string run_dir;  // existing run: its directory
};

struct StudyCell {
  std::string id;  // directory name under DIR/cells, unique in the grid
  StudyRunSource source;
  std::string sensors;                                       // "camera,sonar" etc.
  std::vector<std::pair<std::string, std::string>> options;  // (flag, value) of the varied ones
};

// Every cell, in the order they are run: sensor set outermost, so that cells running side by
// side mostly simulate different runs.
std::vector<StudyCell> StudyCells(const StudySpec& spec);

// The directory of a cell's run inside the study directory (simulated), or the existing run.
std::string CellRunDir(const StudyCell& cell, const std::string& study_dir);
std::string CellOutDir(const StudyCell& cell, const std::string& study_dir);

// The exact invocations a cell runs (argv, without the executable), in order: the simulate (for
// a simulated run not yet written) and the track.
std::vector<std::string> SimulateArgs(const StudySpec& spec, const StudyCell& cell,
                                      const std::string& study_dir);
std::vector<std::string> TrackArgs(const StudySpec& spec, const StudyCell& cell,
                                   const std::string& study_dir);

// True when the cell's track output is complete: errors.csv present with every estimator.
bool CellComplete(const StudySpec& spec, const StudyCell& cell, const std::string& study_dir);

// Quotes a word for a POSIX shell when it needs it.
std::string ShellQuote(const std::string& word);

struct StudyAggregate {
  int cells = 0, complete = 0;
  std::vector<std::string> missing;  // ids of cells without a complete output
  std::vector<std::string> written;  // files written
};

// Builds DIR/table1.md, DIR/ekf_vs_smoothers.md, DIR/study.json and the plots from the cell
// outputs that exist (each written under a temporary name, then renamed).
StudyAggregate AggregateStudy(const StudySpec& spec, const std::string& study_dir);

}  // namespace camsonar
