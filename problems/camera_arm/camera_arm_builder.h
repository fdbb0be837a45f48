// "camera_arm" samples (seed 002's cube placements): one point residual per
// placement,
//   r = W (T_camera_hand(Phi, q_neck, q_arm) * 0 - p_camera),
// the cube centre predicted in the camera frame through the reversed neck
// chain (camera -> head -> root) and the forward arm chain (root -> hand),
// against the stereo measurement; W = chol(Sigma_stereo(p_camera))^-1, so each
// sample carries its own noise model. The equivalent base-frame form is arm
// FK * cube-in-hand - neck FK * T_neck_camera * p_camera. With a camera frame
// fixed to the root (an external sensor) the path has no neck.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "problems/point/point_kind.h"

namespace calib {

// Throws InputError when the model lacks either frame.
std::unique_ptr<PointPathBuilder> MakeCameraArmBuilder(const RobotModel& model,
                                                       const std::string& camera_frame,
                                                       const std::string& hand_frame,
                                                       std::vector<PointSample> samples,
                                                       LossOptions loss = {});

}  // namespace calib
