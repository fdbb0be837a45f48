#include "problems/position/position_builder.h"

namespace calib {

std::unique_ptr<PointPathBuilder> MakePositionBuilder(const RobotModel& model,
                                                      const std::string& frame,
                                                      const std::string& reference_frame,
                                                      std::vector<PointSample> samples,
                                                      LossOptions loss) {
  const int f = model.FrameIndex(reference_frame);
  PointKind kind;
  kind.reference_frame = reference_frame;
  kind.registration_block = f >= 0 && model.frames[f].parent_joint < 0 ? model.TranslationBlock(f) : -1;
  return std::make_unique<PointPathBuilder>(
      "position", std::move(kind), FramePath(model, reference_frame, frame), std::move(samples), std::move(loss));
}

}  // namespace calib
