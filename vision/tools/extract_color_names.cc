// Build tool: copies the Color Names projection table (w2crs, 32768 x 10 float32, van de Weijer
// et al.) out of the installed OpenCV contrib tracking library, so the project carries no copy.
// The build then checks its SHA-256 (cmake/VerifyColorNames.cmake).
//   extract_color_names LIBRARY OUTPUT
#include <cstdio>
#include <cstring>
#include <fstream>
#include <iterator>
#include <vector>

int main(int argc, char** argv) {
  if (argc != 3) {
    std::fprintf(stderr, "usage: %s LIBRARY OUTPUT\n", argv[0]);
    return 2;
  }
  std::ifstream in(argv[1], std::ios::binary);
  if (!in) {
    std::fprintf(stderr, "extract_color_names: cannot read %s\n", argv[1]);
    return 2;
  }
  const std::vector<char> lib((std::istreambuf_iterator<char>(in)),
                              std::istreambuf_iterator<char>());
  constexpr size_t kRows = 32768, kCols = 10, kBytes = kRows * kCols * sizeof(float);
  // The table's first row begins 0.45975, 0.014802, 0.044289 (little-endian float32).
  const float head[3] = {0.45975f, 0.014802f, 0.044289f};
  char pattern[sizeof head];
  std::memcpy(pattern, head, sizeof head);
  size_t found = std::string::npos, count = 0;
  for (size_t i = 0; i + kBytes <= lib.size(); ++i) {
    if (std::memcmp(lib.data() + i, pattern, sizeof pattern) == 0) {
      found = i;
      ++count;
    }
  }
  if (count != 1) {
    std::fprintf(stderr, "extract_color_names: %zu candidate tables in %s (expected 1)\n", count,
                 argv[1]);
    return 1;
  }
  float last[2];
  std::memcpy(last, lib.data() + found + kBytes - kCols * sizeof(float), sizeof last);
  if (std::abs(last[0] - 0.0087778f) > 1e-7f || std::abs(last[1] + 0.015645f) > 1e-7f) {
    std::fprintf(stderr, "extract_color_names: the last row does not begin 0.0087778, -0.015645\n");
    return 1;
  }
  std::ofstream out(argv[2], std::ios::binary);
  out.write(lib.data() + found, kBytes);
  if (!out) {
    std::fprintf(stderr, "extract_color_names: cannot write %s\n", argv[2]);
    return 1;
  }
  return 0;
}
