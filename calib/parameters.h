// Which DH values a job estimates: the free set selected by names or glob
// patterns ("r_*.offset"), bounds, Gaussian priors, and the seed's perturbation
// of initial values (seed 000, eq. 4). The values themselves live in a
// RobotModel's joints (one Ceres parameter block of 4 per joint).
#pragma once

#include <array>
#include <cstdint>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include <ceres/problem.h>

#include "models/robot_model.h"

namespace calib {

struct Prior {
  bool active = false;
  double mean = 0;   // default: the nominal value
  double sigma = 0;  // same unit as the parameter
};

struct ParameterSet {
  // Per joint, per DH coordinate [a, d, alpha, offset].
  std::vector<std::array<bool, kDhSize>> free;
  std::vector<std::array<double, kDhSize>> lower, upper;
  std::vector<std::array<Prior, kDhSize>> prior;

  explicit ParameterSet(const RobotModel& model = RobotModel());
  int NumFree() const;
  // "<joint>.<a|d|alpha|offset>"
  static std::string Name(const RobotModel& model, int joint, int coord);
  static bool IsLength(int coord) { return coord == kDhA || coord == kDhD; }

  // Applies free/fixed masks, bounds and priors to the blocks of `model` that
  // are in `problem` (blocks that no residual reads are left alone).
  void Apply(RobotModel* model, ceres::Problem* problem) const;
};

// Joint/coordinate pairs matching a glob pattern (fnmatch) over parameter
// names; a pattern without '.' matches all four values of matching joints.
std::vector<std::pair<int, int>> MatchParameters(const RobotModel& model, const std::string& pattern);

// Seed eq. (4): x <- x + p * U[-1, 1] * x for every free value in `used`
// (zero values stay zero, as the seed notes).
void PerturbFree(const ParameterSet& set,
                 const std::vector<std::array<bool, kDhSize>>& used,
                 double fraction,
                 std::mt19937_64* rng,
                 RobotModel* model);

}  // namespace calib
