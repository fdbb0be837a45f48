// One number through a printf format, for messages and reports.
#pragma once

#include <cstdio>
#include <string>

namespace calib {

inline std::string Fmt(const char* format, double x) {
  char buf[64];
  std::snprintf(buf, sizeof buf, format, x);
  return buf;
}

}  // namespace calib
