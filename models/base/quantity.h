// A length or an angle for a person to read: three significant digits in the
// unit that fits its size (12.6 µm, 0.546 mm, 2.65 m; 0.193 mrad, 1.25 deg).
// For one value on its own (console lines, verdicts); a table shows its whole
// column in one unit (calib/report/output.h, LengthUnit).
#pragma once

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>

namespace calib {

// `value` rounded to `digits` significant digits (0, non-finite: unchanged),
// so that the unit is chosen on what is shown: 0.9996 mm is "1.00 mm", not "1000 µm".
inline double RoundToSignificant(double value, int digits = 3) {
  if (value == 0.0 || !std::isfinite(value)) return value;
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*e", digits - 1, value);
  return std::strtod(buf, nullptr);
}

// `value` (already in `unit`) with `digits` significant digits, without an
// exponent (a whole number keeps its digits): 2647 -> "2647", 54.49 -> "54.5",
// 0.5 -> "0.500", 9.996 -> "10.0".
inline std::string SignificantDigits(double value, int digits = 3) {
  if (!std::isfinite(value)) return std::isnan(value) ? "nan" : (value > 0 ? "inf" : "-inf");
  const double rounded = RoundToSignificant(value, digits);
  if (rounded == 0.0) return "0";  // -0 too
  const int magnitude = static_cast<int>(std::floor(std::log10(std::fabs(rounded))));
  int decimals = digits - 1 - magnitude;
  if (decimals < 0) decimals = 0;
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*f", decimals, value);
  return buf;
}

// A length in metres: µm below 1 mm, mm below 1 m, else m (0 and non-finite in m).
inline std::string Length(double metres, int digits = 3) {
  const double size = std::fabs(RoundToSignificant(metres, digits));
  if (size < 1e-3 && size > 0.0) return SignificantDigits(metres * 1e6, digits) + " µm";
  if (size < 1.0 && size > 0.0) return SignificantDigits(metres * 1e3, digits) + " mm";
  return SignificantDigits(metres, digits) + " m";
}

// An angle in radians: mrad below 0.01 rad (0.57 deg), else degrees (0 and non-finite in deg).
inline std::string Angle(double radians, int digits = 3) {
  const double size = std::fabs(RoundToSignificant(radians, digits));
  if (size < 1e-2 && size > 0.0) return SignificantDigits(radians * 1e3, digits) + " mrad";
  return SignificantDigits(radians * 180.0 / M_PI, digits) + " deg";
}

}  // namespace calib
