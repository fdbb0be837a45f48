// The parameter blocks of a calibration: the robot model's (a DH block per
// joint, a translation and a rotation per frame) followed by the blocks that
// measurement kinds add (a plane, a contact point). Each block states its
// coordinate names, units and manifold, so that free/fixed masks, bounds,
// priors, Jacobians, covariances and reports treat every block alike.
#pragma once

#include <ceres/manifold.h>

#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "models/robot_model.h"

namespace calib {

enum class Unit { kMetre, kRadian, kPixel, kUnitless };

struct BlockInfo {
  std::string name;                      // "r_elbow", "camera.translation", "table.normal"
  int size = 0;                          // ambient size (values stored)
  std::vector<std::string> coordinates;  // tangent coordinates: "r_elbow.a", "table.n1"
  std::vector<Unit> units;               // per tangent coordinate
  // Tangent coordinates differ from values (a quaternion, a unit vector):
  // then `manifold` must be set, and bounds, priors and perturbation do not apply.
  bool euclidean = true;
  // The manifold with the listed tangent coordinates held (Euclidean blocks:
  // unset, a SubsetManifold is used when some are held). The caller owns it.
  std::function<ceres::Manifold*(const std::vector<int>& fixed)> manifold;
  // Free unless a job fixes it (an unknown contact point: holding it at its
  // guess would make the data lie); other blocks are fixed unless freed.
  bool free_by_default = false;
  int TangentSize() const { return static_cast<int>(coordinates.size()); }
};

class ParameterLayout {
 public:
  ParameterLayout() = default;
  // The model's blocks, in RobotModel block order.
  explicit ParameterLayout(const RobotModel& model);
  // Appends a block; returns its index.
  int Add(BlockInfo block);
  int size() const { return static_cast<int>(blocks_.size()); }
  int num_model_blocks() const { return num_model_blocks_; }
  const BlockInfo& operator[](int b) const { return blocks_[b]; }
  // Index of the block named `name`, or -1.
  int Find(const std::string& name) const;

 private:
  std::vector<BlockInfo> blocks_;
  int num_model_blocks_ = 0;
};

// Tangent coordinates of x relative to `reference` (y - x on the manifold for
// non-Euclidean blocks, the value itself for Euclidean ones).
std::vector<double> TangentValues(const BlockInfo& block, const double* x, const double* reference);

}  // namespace calib
