// `camsonar study`: a grid of simulate + track cells run in worker processes, planned as shell
// commands for GNU parallel or Slurm, and aggregated into tables (eval/study.h).
#pragma once

#include <string>

namespace camsonar {

struct StudyCommandOptions {
  std::string spec;
  std::string out_dir;
  std::string executable;  // this camsonar binary, for the cells' processes
  int jobs = 1;
  bool plan = false, aggregate = false;
  std::string cell;  // run this one cell
};

// Returns the exit status: 0 all cells complete, 1 some cell failed (reported), 2 bad input
// (thrown as InputError or std::invalid_argument).
int RunStudy(const StudyCommandOptions& options);

}  // namespace camsonar
