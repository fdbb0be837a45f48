#include "problems/camera_arm/camera_arm_builder.h"

namespace calib {

std::unique_ptr<PointPathBuilder> MakeCameraArmBuilder(const RobotModel& model,
                                                       const std::string& camera_frame,
                                                       const std::string& hand_frame,
                                                       std::vector<PointSample> samples,
                                                       LossOptions loss) {
  return std::make_unique<PointPathBuilder>(
      "camera_arm", PointKind(), FramePath(model, camera_frame, hand_frame), std::move(samples), std::move(loss));
}

}  // namespace calib
