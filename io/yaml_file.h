// Opening a cv::FileStorage YAML file the way every reader here needs it: a missing file or a
// parse error becomes an InputError naming the file.
#pragma once

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <opencv2/core.hpp>
#include <string>

#include "io/input_error.h"

namespace camsonar {

// `what` names the file in the "missing" message, e.g. "scene file".
inline cv::FileStorage OpenYaml(const std::string& path, const std::string& what) {
  if (!std::filesystem::exists(path)) throw InputError(path, 0, "missing " + what);
  cv::FileStorage storage;
  try {
    if (!storage.open(path, cv::FileStorage::READ | cv::FileStorage::FORMAT_YAML)) {
      throw InputError(path, 0, "cannot open " + what);
    }
  } catch (const cv::Exception& e) {
    throw InputError(path, 0, "not valid YAML: " + e.msg);
  }
  return storage;
}

// The number in `n`, which errors call field 'name': present, numeric, finite and in [lo, hi].
inline double YamlNumber(const cv::FileNode& n, const std::string& path, const std::string& name,
                         double lo, double hi) {
  auto fail = [&](const std::string& what) {
    return InputError(path, 0, "field '" + name + "': " + what);
  };
  if (n.empty()) throw fail("missing field");
  if (!n.isReal() && !n.isInt()) throw fail("is not a number");
  const double v = static_cast<double>(n);
  if (!std::isfinite(v)) throw fail("is not finite");
  if (!(v >= lo && v <= hi)) {
    char buf[160];
    std::snprintf(buf, sizeof buf, "%g is out of range [%g, %g]", v, lo, hi);
    throw fail(buf);
  }
  return v;
}

}  // namespace camsonar
