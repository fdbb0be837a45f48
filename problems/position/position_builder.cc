#include "problems/position/position_builder.h"

namespace calib {

std::unique_ptr<PointPathBuilder> MakePositionBuilder(const RobotModel& model,
                                                      const std::string& frame,
                                                      const std::string& reference_frame,
                                                      std::vector<PointSample> samples,
                                                      LossOptions loss) {
  return std::make_unique<PointPathBuilder>(
      "position", FramePath(model, reference_frame, frame), std::move(samples), std::move(loss));
}

}  // namespace calib
