// A serial robot of any joint convention written as standard DH, the table a
// controller takes: the joint axes at the zero configuration (each found from
// the rigid motion its joint makes, whatever the convention), frame 0 on the
// first axis at the foot of the root's origin, each further frame where the
// common normal of two consecutive axes meets the second, the last frame on
// the last axis level with the first tool frame; a base transform (root ->
// frame 0, the chain's T_root_base) and every frame's tool transform carry
// the rest. The result has the same forward kinematics for every frame; the
// conversion checks that itself. Consecutive axes that are parallel get d = 0
// on the first (DH leaves it free); nearly parallel ones have a far-off common
// normal, and so large d values that cancel: they are listed, because there DH
// is ill-conditioned (Hayati's beta or URDF origins are not).
#pragma once

#include <string>
#include <vector>

#include "models/robot_model.h"

namespace calib {

struct NearParallelAxes {
  std::string first, second;  // joint names
  double angle_rad = 0;       // between the axes
  double distance_m = 0;      // how far off the common normal lies (|d| of the first joint)
};

struct DhConversion {
  bool ok = false;
  std::string reason;  // why not (a branched model, a prismatic joint, skin)
  RobotModel model;    // every joint kDh revolute, the chain's T_root_base the base transform
  std::vector<NearParallelAxes> near_parallel;
  // Largest difference of a frame's pose-matrix entry (m for positions) or
  // of an axis over the check's configurations.
  double check_error = 0;
};

// Near parallel: axes within `parallel_angle_rad` whose common normal lies
// more than 0.01 m from the previous frame.
DhConversion ConvertToDh(const RobotModel& model, double parallel_angle_rad = 0.01);

}  // namespace calib
