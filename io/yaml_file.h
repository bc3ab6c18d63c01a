// Opening a cv::FileStorage YAML file the way every reader here needs it: a missing file or a
// parse error becomes an InputError naming the file.
#pragma once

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

}  // namespace camsonar
