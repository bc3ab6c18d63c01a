// Opening a cv::FileStorage YAML file the way every reader here needs it: a missing file or a
// parse error becomes an InputError naming the file.
#pragma once

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <opencv2/core.hpp>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include "io/enum_names.h"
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

// The fields of one YAML mapping (an options struct's section), read by name into the struct's
// members, which keep their defaults where a field is absent. Every field must be known:
// RejectUnknown() names the first one nothing asked for (a typo would otherwise pass silently).
class YamlFields {
 public:
  // `section` names the mapping in messages ("" for the file's top level).
  YamlFields(const cv::FileNode& node, std::string path, std::string section)
      : node_(node), path_(std::move(path)), section_(std::move(section)) {
    if (!node_.empty() && !node_.isMap()) throw Fail(section_, "must be a mapping of fields");
  }
  bool Has(const char* key) const { return !node_.empty() && !node_[key].empty(); }
  void Number(const char* key, double lo, double hi, double* v) {
    if (!Take(key)) return;
    *v = YamlNumber(node_[key], path_, Name(key), lo, hi);
  }
  void Integer(const char* key, int lo, int hi, int* v) {
    if (!Take(key)) return;
    const double x = YamlNumber(node_[key], path_, Name(key), lo, hi);
    if (x != std::floor(x)) throw Fail(Name(key), "must be a whole number");
    *v = static_cast<int>(x);
  }
  void Bool(const char* key, bool* v) {  // 0 or 1 (cv::FileStorage has no booleans)
    if (!Take(key)) return;
    const double x = YamlNumber(node_[key], path_, Name(key), 0, 1);
    if (x != 0 && x != 1) throw Fail(Name(key), "must be 0 or 1");
    *v = x != 0;
  }
  void String(const char* key, std::string* v) {
    if (!Take(key)) return;
    if (!node_[key].isString()) throw Fail(Name(key), "must be a string");
    *v = static_cast<std::string>(node_[key]);
  }
  // One of `names` (each with its enum value).
  template <typename E>
  void Choice(const char* key, const EnumNames<E>& names, E* v) {
    if (!Take(key)) return;
    const std::string s = node_[key].isString() ? static_cast<std::string>(node_[key]) : "";
    for (const auto& [name, value] : names) {
      if (s == name) {
        *v = value;
        return;
      }
    }
    throw Fail(Name(key), "must be one of " + ListNames(names));
  }
  cv::FileNode Child(const char* key) {
    Take(key);
    return node_.empty() ? cv::FileNode() : node_[key];
  }
  void RejectUnknown() const {
    if (node_.empty()) return;
    for (const std::string& k : node_.keys())
      if (!taken_.count(k)) throw Fail(Name(k.c_str()), "unknown field");
  }

 private:
  bool Take(const char* key) {
    taken_.insert(key);
    return Has(key);
  }
  std::string Name(const char* key) const { return section_.empty() ? key : section_ + "." + key; }
  InputError Fail(const std::string& name, const std::string& what) const {
    return InputError(path_, 0, "field '" + name + "': " + what);
  }
  cv::FileNode node_;
  std::string path_, section_;
  std::set<std::string> taken_;
};

// The other side of YamlFields: records each field's current value as text, so that the
// effective options can be printed as a --config file and written into metrics.json.
class OptionsRecorder {
 public:
  struct Entry {
    std::string section, key, value;
    bool quoted;  // a string (or choice), not a number
  };
  explicit OptionsRecorder(std::string section) : section_(std::move(section)) {}
  void Number(const char* key, double, double, const double* v) { Add(key, Format(*v), false); }
  void Integer(const char* key, int, int, const int* v) { Add(key, std::to_string(*v), false); }
  void Bool(const char* key, const bool* v) { Add(key, *v ? "1" : "0", false); }
  void String(const char* key, const std::string* v) { Add(key, *v, true); }
  template <typename E>
  void Choice(const char* key, const EnumNames<E>& names, const E* v) {
    Add(key, NameOf(names, *v), true);
  }
  const std::vector<Entry>& entries() const { return entries_; }

 private:
  static std::string Format(double v) {
    char buf[64];
    std::snprintf(buf, sizeof buf, "%.10g", v);
    return buf;
  }
  void Add(const char* key, const std::string& value, bool quoted) {
    entries_.push_back({section_, key, value, quoted});
  }
  std::string section_;
  std::vector<Entry> entries_;
};

}  // namespace camsonar
