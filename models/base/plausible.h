// What is plausible for a robot cell: one notion for every reader (URDF,
// robot JSON, job, datasets, option files, flags), so that the same value gets
// the same answer wherever it is written. A value outside is refused where it
// is read, with the rule's words (PlausibleLength's "beyond 100 m: lengths are
// in metres"), before any arithmetic can overflow.
#pragma once

#include <cmath>
#include <string>

namespace calib {
namespace plausible {

// A position, offset or prismatic limit in a cell [m]: a laser tracker's range.
constexpr double kLength_m = 100;
// A DH length [m]: nearly parallel axes put a common normal hundreds of metres
// away (exactly, with d values that cancel).
constexpr double kDhLength_m = 1e4;
// An angle coordinate, joint offset or revolute limit [rad]: one turn either
// way, round-off tolerant (the ROS descriptions write 2 pi as 6.28318530718,
// 4e-13 above it).
constexpr double kAngle_rad = 2 * M_PI;
constexpr double kAngleTolerance_rad = 1e-9;
// A measurement noise (standard deviation): below a nanometre or a nanoradian
// no instrument measures, and the whitened residuals would overflow.
constexpr double kMinSigma = 1e-9;
// A mimic joint's multiplier, by magnitude.
constexpr double kMimicMultiplier = 100;

inline bool Length(double x) { return std::isfinite(x) && std::abs(x) <= kLength_m; }
inline bool DhLength(double x) { return std::isfinite(x) && std::abs(x) <= kDhLength_m; }
inline bool Angle(double x) { return std::isfinite(x) && std::abs(x) <= kAngle_rad + kAngleTolerance_rad; }

// The words of a refusal, after "FIELD: ".
inline std::string LengthRule() { return "beyond 100 m: lengths are in metres"; }
inline std::string AngleRule() { return "larger than 2*pi: angles are in radians"; }
inline std::string SigmaRule() { return "below 1e-9 (a nanometre or nanoradian): is the unit right?"; }

// Why `name` cannot name a joint, variable, frame, chain, patch, plane or
// dataset (empty: it can). Names become CSV columns, JSON keys and parameter
// names: valid UTF-8, no control characters, no ',' or '"', no blanks at
// either end (a CSV reader trims them) and no leading '#' (a comment line).
std::string NameProblem(const std::string& name);

}  // namespace plausible
}  // namespace calib
