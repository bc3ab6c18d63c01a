#include "eval/paper_table1.h"

#include <cstdio>

namespace camsonar {

const std::vector<PaperTableRow>& PaperTable1() {
  static const std::vector<PaperTableRow> rows = {{"SI(C+U)", {0.144, 0.1062, 0.1085}},
                                                  {"SO(C+U)", {0.0752, 0.0378, 0.1167}},
                                                  {"SO(C)", {1.165, 0.1169, 0.2679}},
                                                  {"SO(U)", {0.1413, 0.1364, 0.4366}}};
  return rows;
}

std::string FormatPaperTable1() {
  std::string out = "paper, Table 1 (mean abs error, m):  ";
  const auto& rows = PaperTable1();
  char buf[96];
  for (size_t i = 0; i < rows.size(); ++i) {
    std::snprintf(buf, sizeof buf, "%s x %g y %g z %g", rows[i].setting, rows[i].mae_m[0],
                  rows[i].mae_m[1], rows[i].mae_m[2]);
    out += buf;
    out += i % 2 == 0 ? ";  "
                      : (i + 1 < rows.size() ? ";\n                                     " : "\n");
  }
  return out;
}

}  // namespace camsonar
