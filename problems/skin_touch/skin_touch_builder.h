// "skin_touch" samples (seed 000): a robot touching its own skin. One point
// residual per self-touch along the floating-base chain from the touched
// link's frame (reversed DH) to the touching fingertip; the measured point is
// the mean of the activated taxels, in the touched link's frame.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "problems/point/point_kind.h"

namespace calib {

// Throws InputError when the model has no joint `touched_link` or no frame
// `touching_frame`. `correction_sigma_rad` > 0: errors in the recorded angles
// as unknowns of each sample (PointPathBuilder).
std::unique_ptr<PointPathBuilder> MakeSkinTouchBuilder(const RobotModel& model,
                                                       const std::string& touched_link,
                                                       const std::string& touching_frame,
                                                       std::vector<PointSample> samples,
                                                       LossOptions loss = {},
                                                       double correction_sigma_rad = 0);

// The path those residuals follow.
std::shared_ptr<const KinematicPath> SkinTouchPath(const RobotModel& model,
                                                   const std::string& touched_link,
                                                   const std::string& touching_frame);

}  // namespace calib
