// The paper's Table 1 (mean absolute error per axis, metres), as data: what our figures are
// printed beside. S: simulation (V-REP), G: the GUTS robot; I: indoor, O: outdoor; C: camera,
// U: ultrasound (SI(C+U) is the simulated indoor scene with both sensors).
#pragma once

#include <array>
#include <string>
#include <vector>

namespace camsonar {

struct PaperTableRow {
  const char* setting;  // e.g. "SI(C+U)"
  std::array<double, 3> mae_m;
};

const std::vector<PaperTableRow>& PaperTable1();
// Two lines for the terminal, under our own table.
std::string FormatPaperTable1();

}  // namespace camsonar
