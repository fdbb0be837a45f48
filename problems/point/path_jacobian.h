// The end point of a kinematic path and its derivative with respect to each
// of the path's parameter blocks, by the chain rule across the steps: double
// precision transforms of every step, the end point carried backwards through
// them (u_k = M_k u_{k+1}), the rotation of the steps before carried forwards,
// and only each step's own transform differentiated, with jets over that
// step's values (4 for a DH link, 7 for a frame's translation and quaternion).
// The cost grows with the path's length, not with length times parameters
// as it does when the whole chain is pushed through jets of every parameter.
#pragma once

#include <Eigen/Core>

#include "models/kinematic_path.h"

namespace calib {

// values[k]: the data of path.blocks()[k]; q_local: the path's own angles.
// jacobians[k]: 3 x block_sizes()[k], row-major, or null when not wanted
// (jacobians itself may be null: the point only). Returns the point.
Eigen::Vector3d PathPointJacobians(const KinematicPath& path,
                                   const double* const* values,
                                   const double* q_local,
                                   double* const* jacobians);

}  // namespace calib
