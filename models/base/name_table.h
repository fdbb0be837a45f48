// Options that take one of a few named values (a linear solver, a loss, a
// validation method): an enum and one table of its names. The name is parsed
// once, where the option is read (JsonObject::Choice names the allowed values
// in its error), and written again only for output; code in between compares
// enums, never strings.
#pragma once

#include <optional>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

namespace calib {

template <class E>
class NameTable {
 public:
  NameTable(std::initializer_list<std::pair<E, const char*>> entries) : entries_(entries) {}

  // The name of `value`; every value of the enum is in its table.
  const char* Name(E value) const {
    for (const auto& [v, name] : entries_) {
      if (v == value) return name;
    }
    throw std::logic_error("NameTable: a value without a name");
  }
  std::optional<E> Find(const std::string& name) const {
    for (const auto& [v, n] : entries_) {
      if (name == n) return v;
    }
    return std::nullopt;
  }
  std::vector<std::string> Names() const {
    std::vector<std::string> out;
    for (const auto& [v, n] : entries_) out.push_back(n);
    return out;
  }
  // "a, b, c": the allowed names, for messages.
  std::string List() const {
    std::string out;
    for (const auto& [v, n] : entries_) out += (out.empty() ? "" : ", ") + std::string(n);
    return out;
  }

 private:
  std::vector<std::pair<E, const char*>> entries_;
};

}  // namespace calib
