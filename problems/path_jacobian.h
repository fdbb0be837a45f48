// The end point of a kinematic path and its derivative with respect to each
// of the path's parameter blocks, by the chain rule across the steps: double
// precision transforms of every step, the end point carried backwards through
// them (u_k = M_k u_{k+1}), the rotation of the steps before carried forwards,
// and only each step's own transform differentiated, with jets over that
// step's values (4 for a DH link, 7 for a frame's translation and quaternion;
// a link's sines and cosines enter as jets made from their known derivatives).
// The cost grows with the path's length, not with length times parameters
// as it does when the whole chain is pushed through jets of every parameter.
#pragma once

#include <Eigen/Core>
#include <vector>

#include "models/kinematic_path.h"

namespace calib {

// A sample's joint angles (the path's own, KinematicPath::Variables() order)
// with their sines and cosines, computed once with the sample: a link's
// sin(q + offset) is then sin q cos(offset) + cos q sin(offset), and the
// trigonometry of the offsets and twists, the same for every sample, is
// computed once per value (a per-thread memo keyed by the value itself).
struct PathAngles {
  PathAngles() = default;
  explicit PathAngles(std::vector<double> q_local);
  // q = q_recorded + delta (delta null: + 0), in the storage already held:
  // no allocation once the vectors have grown to the path's size.
  void Assign(const std::vector<double>& q_recorded, const double* delta);
  std::vector<double> q, sin_q, cos_q;
};

// values[k]: the data of path.blocks()[k]. jacobians[k]: 3 x
// block_sizes()[k], row-major, or null when not wanted (jacobians itself may
// be null: the point only). angle_jacobian, when not null: 3 x
// Variables().size(), row-major, the derivative with respect to the path's
// joint angles (errors in the recorded angles). end_point, when not null:
// the point in the path's end frame [m] (a board's corner; null: the end
// frame's origin). Returns the point.
Eigen::Vector3d PathPointJacobians(const KinematicPath& path,
                                   const double* const* values,
                                   const PathAngles& angles,
                                   double* const* jacobians,
                                   double* angle_jacobian = nullptr,
                                   const Eigen::Vector3d* end_point = nullptr);

}  // namespace calib
