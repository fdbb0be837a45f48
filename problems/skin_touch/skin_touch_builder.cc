#include "problems/skin_touch/skin_touch_builder.h"

namespace calib {
namespace {

const bool kRegistered = RegisterBuilder("skin_touch", [](const DatasetSpec& spec, const RobotModel& model) {
  return std::unique_ptr<ProblemBuilder>(new SkinTouchBuilder(spec, model));
});

}  // namespace

SkinTouchBuilder::SkinTouchBuilder(const DatasetSpec& spec, const RobotModel& model)
    : data_(LoadSkinTouchDataset(spec.path, model)) {
  Attachment to;
  model.FrameAttachment(data_.touching_frame, &to);
  Init(spec, model, model.JointAttachment(model.JointIndex(data_.touched_link)), to,
       data_.common.position_sigma_m, data_.common.truth_file);
  for (const SkinTouchSample& s : data_.samples) samples_.push_back({s.q, s.p_s, s.weight});
  for (const SkinTouchSample& s : data_.held_out) held_out_q_.push_back(s.q);
}

void SkinTouchBuilder::WriteSubset(const RobotModel& model,
                                   const std::vector<int>& indices,
                                   const std::filesystem::path& dir,
                                   const std::string& description) const {
  WriteSkinTouchSubset(data_, model, indices, dir, description);
}

}  // namespace calib
