#include "problems/skin_touch_builder.h"

#include <cmath>

#include "calib/json_util.h"
#include "calib/robot_io.h"
#include "problems/skin_touch_residual.h"

namespace calib {
namespace {

const bool kRegistered = RegisterBuilder(
    "skin_touch", [](const DatasetSpec& spec, const RobotModel& model) {
      return std::unique_ptr<ProblemBuilder>(new SkinTouchBuilder(spec, model));
    });

// The truth must describe the same robot: same joints, chains and skin.
void CheckSameStructure(const RobotModel& model, const RobotModel& truth, const std::string& file) {
  bool same = model.joints.size() == truth.joints.size() && model.chains.size() == truth.chains.size();
  for (size_t j = 0; same && j < model.joints.size(); ++j) {
    same = model.joints[j].name == truth.joints[j].name;
  }
  if (!same) {
    throw InputError(file + ": the truth robot '" + truth.name +
                     "' does not have the same joints as the job's robot '" + model.name + "'");
  }
}

}  // namespace

SkinTouchBuilder::SkinTouchBuilder(const DatasetSpec& spec, const RobotModel& model)
    : data_(LoadSkinTouchDataset(spec.path, model)), loss_(spec.loss) {
  Attachment to;
  model.FrameAttachment(data_.touching_frame, &to);
  path_ = std::make_shared<KinematicPath>(
      model, model.JointAttachment(model.JointIndex(data_.touched_link)), to);
  sigma_m_ = spec.sigma_m > 0 ? spec.sigma_m : data_.position_sigma_m;
  if (!(sigma_m_ > 0)) {
    throw InputError(spec.path.string() +
                     ": no measurement noise: state position_sigma_m in the dataset or "
                     "sigma_m in the job's dataset entry");
  }
  if (!data_.truth_file.empty()) {
    truth_ = std::make_unique<RobotModel>(LoadRobotModel(data_.truth_file));
    CheckSameStructure(model, *truth_, data_.truth_file.string());
  }
}

void SkinTouchBuilder::AddResidualBlocks(RobotModel* model, ceres::Problem* problem) const {
  std::vector<double*> blocks;
  for (int j : path_->joints()) blocks.push_back(model->joints[j].dh.data());
  // One loss object shared by the dataset's blocks; the problem owns it.
  ceres::LossFunction* loss = MakeLoss(loss_);
  for (const SkinTouchSample& s : data_.samples) {
    const double scale = std::sqrt(s.weight) / sigma_m_;
    problem->AddResidualBlock(SkinTouchResidual::Create(path_, s.q, s.p_s, scale), loss, blocks);
  }
}

Eigen::Vector3d SkinTouchBuilder::Predict(const RobotModel& model, const std::vector<double>& q) const {
  return path_->Evaluate(model, q.data()).topRightCorner<3, 1>();
}

std::vector<double> SkinTouchBuilder::SampleErrors(const RobotModel& model) const {
  std::vector<double> errors;
  for (const SkinTouchSample& s : data_.samples) errors.push_back((Predict(model, s.q) - s.p_s).norm());
  return errors;
}

std::vector<double> SkinTouchBuilder::HeldOutErrors(const RobotModel& model) const {
  std::vector<double> errors;
  if (!truth_) return errors;
  for (const SkinTouchSample& s : data_.held_out) {
    errors.push_back((Predict(model, s.q) - Predict(*truth_, s.q)).norm());
  }
  return errors;
}

std::vector<PathJoint> SkinTouchBuilder::path() const {
  std::vector<PathJoint> out;
  for (const PathStep& s : path_->steps()) {
    if (s.is_link) out.push_back({path_->joints()[s.block], s.reversed});
  }
  return out;
}

}  // namespace calib
