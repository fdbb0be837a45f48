// Which parameters a job estimates: the free set selected by names or glob
// patterns ("r_*.offset", "camera"), bounds, Gaussian priors, and the seed's
// perturbation of initial values (seed 000, eq. 4). The values themselves live
// in a RobotModel's parameter blocks: one DH block of 4 per joint, and a
// translation (3) and a rotation (unit quaternion, 3 tangent coordinates) per
// frame. Everything here is indexed by block and tangent coordinate.
#pragma once

#include <cstdint>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include <ceres/manifold.h>
#include <ceres/problem.h>

#include "models/robot_model.h"

namespace calib {

struct Prior {
  bool active = false;
  double mean = 0;   // default: the nominal value
  double sigma = 0;  // same unit as the parameter
};

// A tangent coordinate of a parameter block.
struct Coordinate {
  int block = -1;
  int index = -1;
  std::string name;    // "<joint>.a", "<frame>.tx", "<frame>.rx"
  bool length = false; // metres (a, d, t*), else radians (alpha, offset, r*)
  bool rotation = false;
};

// Every tangent coordinate of the model, block by block.
std::vector<Coordinate> Coordinates(const RobotModel& model);

// Per block, per tangent coordinate.
template <typename T>
using PerCoordinate = std::vector<std::vector<T>>;

struct ParameterSet {
  PerCoordinate<bool> free;
  PerCoordinate<double> lower, upper;  // DH and translation coordinates only
  PerCoordinate<Prior> prior;          // DH and translation coordinates only

  explicit ParameterSet(const RobotModel& model = RobotModel());
  int NumFree() const;
  bool AnyFree(int block) const;
  static bool IsLength(int coord) { return coord == kDhA || coord == kDhD; }

  // Applies free/fixed masks (SubsetManifold; RotationManifold for rotations),
  // bounds and priors to the blocks of `model` that are in `problem` (blocks
  // that no residual reads are left alone).
  void Apply(RobotModel* model, ceres::Problem* problem) const;
};

// Unit quaternions (Eigen order x, y, z, w) with a rotation vector as tangent:
// Plus(q, d) = exp(d) * q, a rotation by |d| rad about d in the parent frame.
// Tangent coordinates listed in `fixed` are held (e.g. a camera free in yaw only).
class RotationManifold : public ceres::Manifold {
 public:
  explicit RotationManifold(const std::vector<int>& fixed = {});
  int AmbientSize() const override { return 4; }
  int TangentSize() const override { return static_cast<int>(free_.size()); }
  bool Plus(const double* x, const double* delta, double* x_plus_delta) const override;
  bool PlusJacobian(const double* x, double* jacobian) const override;
  bool Minus(const double* y, const double* x, double* y_minus_x) const override;
  bool MinusJacobian(const double* x, double* jacobian) const override;

 private:
  std::vector<int> free_;  // tangent coordinates (0..2) that move
};

// Coordinates whose names match a glob pattern (fnmatch); a pattern without '.'
// matches every coordinate of matching joints and frames.
std::vector<Coordinate> MatchParameters(const RobotModel& model, const std::string& pattern);

// Values of every coordinate of `model`: DH and translation values as they are,
// rotations as the rotation vector of q * q_reference^-1 (rad), the tangent
// coordinates of the quaternion manifold about `reference`.
std::vector<double> CoordinateValues(const RobotModel& model, const RobotModel& reference);

// Seed eq. (4): x <- x + p * U[-1, 1] * x for every free DH or translation value
// in `used` (zero values stay zero, as the seed notes). Rotations are not
// perturbed.
void PerturbFree(const ParameterSet& set,
                 const PerCoordinate<bool>& used,
                 double fraction,
                 std::mt19937_64* rng,
                 RobotModel* model);

// A model's block values and back.
std::vector<std::vector<double>> BlockValues(const RobotModel& model);
void SetBlockValues(const std::vector<std::vector<double>>& values, RobotModel* model);

}  // namespace calib
