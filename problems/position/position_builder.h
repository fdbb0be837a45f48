// "position" samples: the measured position of a frame of the robot (a tool
// point, a reflector) in a reference frame (the root, a tracker or sensor
// frame), as a laser tracker or a probe gives them. One point residual each
// (problems/point/point_kind.h); a reference frame attached to the root (a
// tracker) gets its registration guessed from the data.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "problems/point/point_kind.h"

namespace calib {

// Throws InputError when the model lacks either frame ("root" is the root).
std::unique_ptr<PointPathBuilder> MakePositionBuilder(const RobotModel& model,
                                                      const std::string& frame,
                                                      const std::string& reference_frame,
                                                      std::vector<PointSample> samples,
                                                      LossOptions loss = {});

}  // namespace calib
