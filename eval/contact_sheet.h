// A contact sheet: 12 frames of a run, chosen to show full and partial occlusions and clear
// views, with the true box drawn, for a person to look at.
#pragma once

#include <string>

#include "io/run.h"

namespace camsonar {

void WriteContactSheet(const Run& run, int count, const std::string& png_path);

}  // namespace camsonar
