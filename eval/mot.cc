#include "eval/mot.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <set>
#include <sstream>
#include <utility>

#include "io/input_error.h"
#include "io/input_file.h"

namespace camsonar {

std::vector<MotBox> ReadMotGroundTruth(const std::string& path) {
  RequireRegularFile(path, "MOT ground truth");
  std::ifstream in(path);
  if (!in) throw InputError(path, 0, "cannot be opened");
  std::vector<MotBox> out;
  std::set<std::pair<long, long>> seen;
  std::string line;
  int n = 0;
  while (std::getline(in, line)) {
    ++n;
    if (line.size() > 65536) throw InputError(path, n, "line longer than 65536 bytes");
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.find_first_not_of(" \t") == std::string::npos) continue;
    if (out.size() >= 10000000) throw InputError(path, n, "more than 10^7 boxes");
    std::vector<double> v;
    std::stringstream s(line);
    std::string tok;
    while (std::getline(s, tok, ',')) {
      const size_t a = tok.find_first_not_of(" \t"), b = tok.find_last_not_of(" \t");
      tok = a == std::string::npos ? "" : tok.substr(a, b - a + 1);
      char* end = nullptr;
      const double x = std::strtod(tok.c_str(), &end);
      if (tok.empty() || *end != '\0') throw InputError(path, n, Excerpt(tok) + " is not a number");
      v.push_back(x);
    }
    if (v.size() < 7 || v.size() > 10)
      throw InputError(path, n,
                       "expected 7 to 10 values (frame, id, left, top, width, height, "
                       "consider, ...), found " +
                           std::to_string(v.size()));
    for (int k = 0; k < 7; ++k)
      if (!std::isfinite(v[k]))
        throw InputError(path, n, "value " + std::to_string(k + 1) + " is not finite");
    if (v[0] != std::floor(v[0]) || v[0] < 1 || v[0] >= 1e9)
      throw InputError(path, n, "frame must be a whole number from 1");
    if (v[1] != std::floor(v[1]) || v[1] < -1 || v[1] >= 1e9)
      throw InputError(path, n, "id must be a whole number");
    if (!(v[4] > 0 && v[5] > 0 && v[4] < 1e5 && v[5] < 1e5))
      throw InputError(path, n, "width and height must be positive (and below 10^5)");
    if (std::abs(v[2]) > 1e6 || std::abs(v[3]) > 1e6)
      throw InputError(path, n, "box corner beyond 10^6 px");
    if (v[6] != 0 && v[6] != 1) throw InputError(path, n, "consider must be 0 or 1");
    MotBox b;
    b.frame = static_cast<long>(v[0]);
    b.id = static_cast<long>(v[1]);
    // MOT's left/top are 1-based: the image's first pixel is at 1.
    b.box = {v[2] - 1 + v[4] / 2, v[3] - 1 + v[5] / 2, v[4], v[5]};
    b.consider = v[6] != 0;
    if (!seen.insert({b.id, b.frame}).second)
      throw InputError(
          path, n,
          "a second box for id " + std::to_string(b.id) + " in frame " + std::to_string(b.frame));
    out.push_back(b);
  }
  if (out.empty()) throw InputError(path, 0, "no boxes");
  return out;
}

std::map<long, std::vector<MotBox>> MotTracks(const std::vector<MotBox>& boxes) {
  std::map<long, std::vector<MotBox>> tracks;
  for (const MotBox& b : boxes) tracks[b.id].push_back(b);
  for (auto& [id, t] : tracks)
    std::sort(t.begin(), t.end(),
              [](const MotBox& a, const MotBox& b) { return a.frame < b.frame; });
  return tracks;
}

}  // namespace camsonar
