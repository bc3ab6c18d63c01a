// `camsonar train-sonar` and `camsonar eval-sonar`.
#pragma once

#include <string>

namespace camsonar {

// Trains the four receiver models from a sweep directory (run.yaml + sweep.csv).
void TrainSonar(const std::string& sweep_dir, const std::string& out_file);

struct SonarEvalSummary {
  std::string table;  // for the terminal
};

// Runs the GPR localiser and the trilateration baseline over a run with truth and writes
// metrics.json and both measurement logs into out_dir.
SonarEvalSummary EvalSonar(const std::string& run_dir, const std::string& model_file,
                           const std::string& out_dir);

}  // namespace camsonar
