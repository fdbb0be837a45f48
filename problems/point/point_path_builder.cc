#include "problems/point/point_path_builder.h"

#include <cmath>

#include <Eigen/Cholesky>
#include <cstdio>

#include "datasets/io/json_reader.h"
#include "datasets/io/robot_io.h"
#include "problems/point/point_residual.h"

namespace calib {
namespace {

// The truth must describe the same robot: the same joints in the same order.
void CheckSameStructure(const RobotModel& model, const RobotModel& truth, const std::string& file) {
  bool same = model.joints.size() == truth.joints.size() && model.chains.size() == truth.chains.size();
  for (size_t j = 0; same && j < model.joints.size(); ++j) same = model.joints[j].name == truth.joints[j].name;
  if (!same) {
    throw InputError(file + ": the truth robot '" + truth.name +
                     "' does not have the same joints as the job's robot '" + model.name + "'");
  }
}

}  // namespace

void PointPathBuilder::Init(const DatasetSpec& spec,
                            const RobotModel& model,
                            const Attachment& from,
                            const Attachment& to,
                            double dataset_sigma_m,
                            const std::filesystem::path& truth_file) {
  path_ = std::make_shared<KinematicPath>(model, from, to);
  loss_ = spec.loss;
  sigma_stated_ = spec.sigma_m > 0 || dataset_sigma_m > 0;
  sigma_m_ = spec.sigma_m > 0 ? spec.sigma_m : dataset_sigma_m > 0 ? dataset_sigma_m : 1.0;
  if (!sigma_stated_) {
    std::fprintf(stderr,
                 "warning: %s: no measurement noise stated (position_sigma_m in the dataset or sigma_m "
                 "in the job): residuals are in metres and covariances are scaled by the fitted variance\n",
                 spec.path.c_str());
  }
  if (!truth_file.empty()) {
    truth_ = std::make_unique<RobotModel>(LoadRobotModel(truth_file));
    CheckSameStructure(model, *truth_, truth_file.string());
  }
}

std::vector<ceres::ResidualBlockId> PointPathBuilder::AddResidualBlocks(RobotModel* model,
                                                                        ceres::Problem* problem) const {
  std::vector<double*> blocks;
  for (int b : path_->blocks()) blocks.push_back(model->BlockData(b));
  // One loss object shared by the dataset's blocks; the problem owns it.
  ceres::LossFunction* loss = MakeLoss(loss_);
  std::vector<ceres::ResidualBlockId> ids;
  for (size_t i = 0; i < samples_.size(); ++i) {
    const PointSample& s = samples_[i];
    const Eigen::Matrix3d whitening = ResidualToMetres(static_cast<int>(i)).inverse();
    ids.push_back(problem->AddResidualBlock(PointResidual::Create(path_, s.q, s.target, whitening), loss, blocks));
  }
  return ids;
}

Eigen::MatrixXd PointPathBuilder::ResidualToMetres(int sample) const {
  const PointSample& s = samples_[sample];
  // Sigma = L L^T: r = L^-1 e is white, and e = L r.
  if (!s.covariance.isZero()) return Eigen::Matrix3d(s.covariance.llt().matrixL()) / std::sqrt(s.weight);
  return Eigen::Matrix3d::Identity() * (sigma_m_ / std::sqrt(s.weight));
}

Eigen::Vector3d PointPathBuilder::Predict(const RobotModel& model, const std::vector<double>& q) const {
  return path_->Evaluate(model, q.data()).topRightCorner<3, 1>();
}

std::vector<double> PointPathBuilder::SampleErrors(const RobotModel& model) const {
  std::vector<double> errors;
  for (const PointSample& s : samples_) errors.push_back((Predict(model, s.q) - s.target).norm());
  return errors;
}

std::vector<double> PointPathBuilder::HeldOutErrors(const RobotModel& model) const {
  std::vector<double> errors;
  if (!truth_) return errors;
  for (const std::vector<double>& q : held_out_q_) errors.push_back((Predict(model, q) - Predict(*truth_, q)).norm());
  return errors;
}

std::vector<PathJoint> PointPathBuilder::path() const {
  std::vector<PathJoint> out;
  for (const PathStep& s : path_->steps()) {
    if (s.kind == PathStep::kLink) out.push_back({s.block, s.reversed});  // DH block = joint index
  }
  return out;
}

}  // namespace calib
