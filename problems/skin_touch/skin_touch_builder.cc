#include "problems/skin_touch/skin_touch_builder.h"

#include "models/base/errors.h"

namespace calib {

std::shared_ptr<const KinematicPath> SkinTouchPath(const RobotModel& model,
                                                   const std::string& touched_link,
                                                   const std::string& touching_frame) {
  const int touched = model.JointIndex(touched_link);
  if (touched < 0) throw InputError("robot '" + model.name + "' has no joint '" + touched_link + "'");
  Attachment to;
  if (!model.FrameAttachment(touching_frame, &to)) {
    throw InputError("robot '" + model.name + "' has no frame '" + touching_frame + "'");
  }
  return std::make_shared<KinematicPath>(model, model.JointAttachment(touched), to);
}

std::unique_ptr<PointPathBuilder> MakeSkinTouchBuilder(const RobotModel& model,
                                                       const std::string& touched_link,
                                                       const std::string& touching_frame,
                                                       std::vector<PointSample> samples,
                                                       LossOptions loss,
                                                       double correction_sigma_rad) {
  return std::make_unique<PointPathBuilder>("skin_touch",
                                            PointKind(),
                                            SkinTouchPath(model, touched_link, touching_frame),
                                            std::move(samples),
                                            std::move(loss),
                                            correction_sigma_rad);
}

}  // namespace calib
