// Opening a cv::FileStorage YAML file the way every reader here needs it: a missing file or a
// parse error becomes an InputError naming the file.
#pragma once

#include <cctype>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <opencv2/core.hpp>
#include <set>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "io/enum_names.h"
#include "io/input_error.h"
#include "io/input_file.h"

namespace camsonar {

// Flow brackets nested deeper than this, or lines indented further, are refused before parsing:
// OpenCV's parser recurses once per level, and 100,000 levels overflow the stack.
constexpr int kMaxYamlDepth = 64;
constexpr size_t kMaxYamlIndent = 256;
constexpr std::uintmax_t kMaxYamlBytes = std::uintmax_t{64} << 20;

// What is wrong with the text's shape before OpenCV parses it, and on which line (1-based; 0:
// nothing). Nesting beyond the limits overflows OpenCV's recursive parser; and its parser
// loops forever on block indentation that matches no enclosing level (found by tests/fuzz:
// "%YAML:1.0\n  s: 5\n.0e-\n", a first entry indented and a later one not), so the block
// structure is checked here: the first entry starts in column 1, and a line that does not go
// deeper returns to the indentation of a level still open. Lines inside flow collections
// ([...], {...}) and quoted strings, comments and blank lines are not block structure.
struct YamlShapeProblem {
  int line = 0;
  std::string what;
};
inline YamlShapeProblem YamlShape(const std::string& text) {
  int depth = 0, line = 0;
  char quote = 0;
  std::vector<size_t> levels;  // indentation of each open block level
  bool seen_entry = false;
  size_t pos = 0;
  while (pos <= text.size()) {
    size_t end = text.find('\n', pos);
    if (end == std::string::npos) end = text.size();
    ++line;
    const std::string l = text.substr(pos, end - pos);
    pos = end + 1;
    size_t indent = 0;
    while (indent < l.size() && l[indent] == ' ') ++indent;
    if (indent > kMaxYamlIndent) return {line, "indented more than 256 columns"};
    const std::string rest = l.substr(indent);
    const bool outside = depth == 0 && quote == 0;
    bool entry = outside && !rest.empty() && rest[0] != '#' && rest[0] != '\r';
    // Also found by tests/fuzz to hang the parser ("---d:]\n: --\nF"): a document marker with
    // more on its line, and an entry without a key.
    if (entry && rest.rfind("---", 0) == 0 &&
        rest.find_first_not_of(" \r", 3) != std::string::npos &&
        rest[rest.find_first_not_of(" \r", 3)] != '#')
      return {line, "a line starting with --- must hold the document marker alone"};
    if (entry && rest[0] == ':') return {line, "an entry without a key"};
    // Every camsonar file is a mapping at its top; a flow collection there ("[]tar-\na", found
    // by tests/fuzz) hangs OpenCV 4.6's parser.
    if (entry && indent == 0 && (rest[0] == '[' || rest[0] == '{'))
      return {line, "the top level must be fields (key: value), not a [list] or {map}"};
    if (entry && !seen_entry && rest[0] == '%') {
      // The directive alone ("%YAML:1.0"): anything after it once opened a flow collection
      // that hid the rest of the file from these checks and hung the parser (tests/fuzz).
      size_t k = 5;
      const bool yaml =
          rest.rfind("%YAML", 0) == 0 && rest.size() > 5 && (rest[5] == ':' || rest[5] == ' ');
      if (yaml) {
        k = 6;
        while (k < rest.size() &&
               (std::isdigit(static_cast<unsigned char>(rest[k])) || rest[k] == '.'))
          ++k;
      }
      if (!yaml || rest.find_first_not_of(" \r", k) != std::string::npos)
        return {line, "a directive line must be %YAML:1.0 alone"};
      continue;
    }
    if (entry && !seen_entry && rest.rfind("---", 0) == 0) entry = false;
    if (entry) {
      if (!seen_entry) {
        if (indent != 0) return {line, "the first entry must start in column 1"};
        levels.assign(1, 0);
        seen_entry = true;
      } else if (indent > levels.back()) {
        levels.push_back(indent);
      } else {
        while (levels.back() > indent && levels.size() > 1) levels.pop_back();
        if (levels.back() != indent) return {line, "indentation matches no enclosing level"};
      }
    }
    for (size_t i = 0; i < rest.size(); ++i) {
      const char c = rest[i];
      if (quote) {
        if (quote == '"' && c == '\\')
          ++i;  // an escaped character
        else if (c == quote)
          quote = 0;
      } else if (c == '"' || c == '\'') {
        quote = c;
      } else if (c == '#') {
        break;  // a comment, to the end of the line
      } else if (c == '[' || c == '{') {
        if (++depth > kMaxYamlDepth) return {line, "nested deeper than 64 levels"};
      } else if ((c == ']' || c == '}') && depth > 0) {
        --depth;
      }
    }
    if (levels.size() > static_cast<size_t>(kMaxYamlDepth))
      return {line, "nested deeper than 64 levels"};
  }
  return {};
}

// A key repeated in one mapping (OpenCV keeps both and reads the first), anywhere below `n`.
inline void RejectDuplicateKeys(const cv::FileNode& n, const std::string& path,
                                const std::string& name, int depth = 0) {
  if (depth > kMaxYamlDepth) throw InputError(path, 0, "nested deeper than 64 levels");
  if (n.isMap()) {
    std::set<std::string> seen;
    for (const std::string& k : n.keys()) {
      const std::string field = name.empty() ? k : name + "." + k;
      if (!seen.insert(k).second) throw InputError(path, 0, "field '" + field + "' appears twice");
    }
    for (const std::string& k : seen)
      RejectDuplicateKeys(n[k], path, name.empty() ? k : name + "." + k, depth + 1);
  } else if (n.isSeq()) {
    // In order: OpenCV's n[i] walks from the start, which makes a long list quadratic.
    size_t i = 0;
    for (const cv::FileNode item : n)
      RejectDuplicateKeys(item, path, name + "[" + std::to_string(i++) + "]", depth + 1);
  }
}

// The 1-based line of `key` in a YAML file's text: at the top level (column 1), or, with a parent,
// the first line below the parent's that holds "key:" further indented. 0 when not found.
inline int YamlKeyLine(const std::string& text, const std::string& key,
                       const std::string& parent = "") {
  std::istringstream in(text);
  std::string line;
  int n = 0;
  bool inside = parent.empty();
  auto starts = [](const std::string& l, size_t indent, const std::string& k) {
    return l.compare(indent, k.size(), k) == 0 && l.size() > indent + k.size() &&
           (l[indent + k.size()] == ':' || l[indent + k.size()] == ' ');
  };
  while (std::getline(in, line)) {
    ++n;
    const size_t indent = line.find_first_not_of(' ');
    if (indent == std::string::npos) continue;
    if (!parent.empty()) {
      if (indent == 0) {
        if (inside) return 0;
        inside = starts(line, 0, parent);
        continue;
      }
      if (inside && starts(line, indent, key)) return n;
    } else if (indent == 0 && starts(line, 0, key)) {
      return n;
    }
  }
  return 0;
}

// `what` names the file in the "missing" message, e.g. "scene file". The file must be a regular
// file of at most 64 MiB, nested at most 64 levels, a mapping at its top, with no key repeated.
inline cv::FileStorage OpenYaml(const std::string& path, const std::string& what) {
  RequireRegularFile(path, what, kMaxYamlBytes);
  std::ifstream in(path, std::ios::binary);
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (!in && !in.eof()) throw InputError(path, 0, "cannot read " + what);
  if (const YamlShapeProblem p = YamlShape(text); p.line > 0)
    throw InputError(path, p.line, "not YAML camsonar reads: " + p.what);
  if (text.find('\0') != std::string::npos) throw InputError(path, 0, "holds a NUL byte: not YAML");
  cv::FileStorage storage;
  try {
    if (!storage.open(
            text, cv::FileStorage::READ | cv::FileStorage::MEMORY | cv::FileStorage::FORMAT_YAML)) {
      throw InputError(path, 0, "cannot open " + what);
    }
  } catch (const cv::Exception& e) {
    throw InputError(path, 0, "not valid YAML: " + e.msg);
  } catch (const std::exception& e) {
    // OpenCV's parser lets some of its own failures out as std::length_error and the like
    // (found by tests/fuzz: "%YAML:1.\n   t:0\n   :").
    throw InputError(path, 0, std::string("not valid YAML (") + e.what() + ")");
  }
  if (!storage.root().isMap()) throw InputError(path, 0, "must be a YAML mapping at its top level");
  RejectDuplicateKeys(storage.root(), path, "");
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
