// MOTChallenge ground truth (gt.txt): one row per box, "frame, id, left, top, width, height,
// consider, X, Y, Z" (at least the first seven), frames 1-based, boxes by their top-left corner in
// MOT's 1-based pixel convention. Every row is checked; a bad one is an InputError naming the
// file and line.
#pragma once

#include <map>
#include <string>
#include <vector>

#include "models/box_model.h"

namespace camsonar {

struct MotBox {
  long frame = 0;  // 1-based
  long id = 0;
  PixelBox box;  // centre and size, 0-based pixels
  bool consider = true;
};

// Frames and ids bounded (at most 10^7 rows, frames and ids below 10^9), boxes finite with
// positive size; one box per (frame, id).
std::vector<MotBox> ReadMotGroundTruth(const std::string& path);

// The boxes of each id, in frame order.
std::map<long, std::vector<MotBox>> MotTracks(const std::vector<MotBox>& boxes);

}  // namespace camsonar
