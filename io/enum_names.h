// An enum's spellings in files and on the command line, in one table per enum: the name of a
// value, and the value of a name (with the choices listed when it is not one of them).
#pragma once

#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

namespace camsonar {

template <typename E>
using EnumNames = std::vector<std::pair<const char*, E>>;

template <typename E>
const char* NameOf(const EnumNames<E>& names, E value) {
  for (const auto& [name, v] : names)
    if (v == value) return name;
  return "?";
}

// "a, b or c".
template <typename E>
std::string ListNames(const EnumNames<E>& names) {
  std::string out;
  for (size_t i = 0; i < names.size(); ++i)
    out += (i == 0 ? "" : i + 1 == names.size() ? " or " : ", ") + std::string(names[i].first);
  return out;
}

// std::invalid_argument "WHAT must be a, b or c, not 'name'" when `name` is none of them.
template <typename E>
E ParseName(const EnumNames<E>& names, const std::string& name, const std::string& what) {
  for (const auto& [n, v] : names)
    if (name == n) return v;
  throw std::invalid_argument(what + " must be " + ListNames(names) + ", not '" + name + "'");
}

}  // namespace camsonar
