// A small JSON writer for metrics files: objects, numbers and strings, in insertion order.
#pragma once

#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

namespace camsonar {

class JsonWriter {
 public:
  JsonWriter& Begin(const std::string& key = "") { return Open(key, '{'); }
  JsonWriter& End() { return Close('}'); }
  JsonWriter& Number(const std::string& key, double v) {
    Key(key);
    if (!std::isfinite(v)) {
      out_ += "null";
    } else {
      char buf[64];
      std::snprintf(buf, sizeof buf, "%.10g", v);
      out_ += buf;
    }
    return *this;
  }
  JsonWriter& String(const std::string& key, const std::string& v) {
    Key(key);
    out_ += '"';
    for (char c : v) {
      if (c == '"' || c == '\\') out_ += '\\';
      if (c == '\n') {
        out_ += "\\n";
        continue;
      }
      out_ += c;
    }
    out_ += '"';
    return *this;
  }
  const std::string& str() const { return out_; }

 private:
  JsonWriter& Open(const std::string& key, char c) {
    Key(key);
    out_ += c;
    first_.push_back(true);
    return *this;
  }
  JsonWriter& Close(char c) {
    first_.pop_back();
    out_ += '\n' + std::string(2 * first_.size(), ' ') + c;
    return *this;
  }
  void Key(const std::string& key) {
    if (!first_.empty()) {
      if (!first_.back()) out_ += ',';
      first_.back() = false;
      out_ += '\n' + std::string(2 * first_.size(), ' ');
    }
    if (!key.empty()) out_ += '"' + key + "\": ";
  }
  std::string out_;
  std::vector<bool> first_;
};

}  // namespace camsonar
