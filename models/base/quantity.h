// A length or an angle for a person to read: three significant digits in the
// unit that fits its size (12.6 µm, 0.546 mm, 2.65 m; 0.193 mrad, 1.25 deg).
// For one value on its own (console lines, verdicts); a table shows its whole
// column in one unit (calib/report/output.h, LengthUnit).
#pragma once

#include <cmath>
#include <cstdio>
#include <string>

namespace calib {

// `value` (already in `unit`) with `digits` significant digits, without an
// exponent: 2647 -> "2647", 54.49 -> "54.5", 0.5 -> "0.500".
inline std::string SignificantDigits(double value, int digits = 3) {
  if (!std::isfinite(value)) return std::isnan(value) ? "nan" : (value > 0 ? "inf" : "-inf");
  if (value == 0.0) return "0";
  const int magnitude = static_cast<int>(std::floor(std::log10(std::fabs(value))));
  int decimals = digits - 1 - magnitude;
  if (decimals < 0) decimals = 0;
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", decimals, value);
  return buf;
}

// A length in metres: µm below 1 mm, mm below 1 m, else m.
inline std::string Length(double metres, int digits = 3) {
  const double size = std::fabs(metres);
  if (size < 1e-3 && size > 0.0) return SignificantDigits(metres * 1e6, digits) + " µm";
  if (size < 1.0 && size > 0.0) return SignificantDigits(metres * 1e3, digits) + " mm";
  return SignificantDigits(metres, digits) + " m";
}

// An angle in radians: mrad below 0.01 rad (0.57 deg), else degrees.
inline std::string Angle(double radians, int digits = 3) {
  const double size = std::fabs(radians);
  if (size < 1e-2 && size > 0.0) return SignificantDigits(radians * 1e3, digits) + " mrad";
  return SignificantDigits(radians * 180.0 / M_PI, digits) + " deg";
}

}  // namespace calib
