#include "models/base/plausible.h"

#include <cstdio>

namespace calib {
namespace plausible {
namespace {

// Length of the UTF-8 sequence starting at s[i] (0: not a valid one).
size_t Utf8Sequence(const std::string& s, size_t i) {
  const auto byte = [&](size_t k) { return static_cast<unsigned char>(s[k]); };
  const unsigned char c = byte(i);
  if (c < 0x80) return 1;
  size_t n = 0;
  unsigned int code = 0;
  if ((c & 0xE0) == 0xC0) {
    n = 2;
    code = c & 0x1F;
  } else if ((c & 0xF0) == 0xE0) {
    n = 3;
    code = c & 0x0F;
  } else if ((c & 0xF8) == 0xF0) {
    n = 4;
    code = c & 0x07;
  } else {
    return 0;
  }
  if (i + n > s.size()) return 0;
  for (size_t k = 1; k < n; ++k) {
    if ((byte(i + k) & 0xC0) != 0x80) return 0;
    code = (code << 6) | (byte(i + k) & 0x3F);
  }
  // Overlong forms, surrogates and code points past U+10FFFF.
  const unsigned int smallest[] = {0, 0, 0x80, 0x800, 0x10000};
  if (code < smallest[n] || (code >= 0xD800 && code <= 0xDFFF) || code > 0x10FFFF) return 0;
  return n;
}

}  // namespace

std::string NameProblem(const std::string& name) {
  if (name.empty()) return "an empty name";
  for (size_t i = 0; i < name.size();) {
    const unsigned char c = static_cast<unsigned char>(name[i]);
    const size_t n = Utf8Sequence(name, i);
    if (n == 0) {
      char hex[8];
      std::snprintf(hex, sizeof hex, "0x%02X", c);
      return "the byte " + std::string(hex) + " at position " + std::to_string(i) + ", which is not UTF-8";
    }
    if (c < 0x20 || c == 0x7F) return "a control character (a tab, a line break) at position " + std::to_string(i);
    if (c == ',' || c == '"') {
      return std::string("a '") + static_cast<char>(c) + "' at position " + std::to_string(i) +
             " (names become CSV columns)";
    }
    i += n;
  }
  if (name.front() == ' ' || name.back() == ' ') return "blanks at an end (a CSV reader trims them)";
  if (name.front() == '#') return "a leading '#' (a CSV comment line)";
  return "";
}

}  // namespace plausible
}  // namespace calib
