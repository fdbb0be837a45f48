// Builder for "skin_touch" datasets: one SkinTouchResidual per sample.
#pragma once

#include <memory>

#include "datasets/skin_touch_dataset.h"
#include "models/kinematic_path.h"
#include "problems/problem_builder.h"

namespace calib {

class SkinTouchBuilder : public ProblemBuilder {
 public:
  SkinTouchBuilder(const DatasetSpec& spec, const RobotModel& model);

  const std::string& kind() const override { return kind_; }
  int num_samples() const override { return static_cast<int>(data_.samples.size()); }
  double sigma_m() const override { return sigma_m_; }
  void AddResidualBlocks(RobotModel* model, ceres::Problem* problem) const override;
  std::vector<double> SampleErrors(const RobotModel& model) const override;
  const RobotModel* truth() const override { return truth_.get(); }
  std::vector<double> HeldOutErrors(const RobotModel& model) const override;
  std::vector<PathJoint> path() const override;
  nlohmann::json metadata() const override { return data_.metadata; }

  const SkinTouchDataset& data() const { return data_; }
  // Fingertip position in the touched link frame [m].
  Eigen::Vector3d Predict(const RobotModel& model, const std::vector<double>& q) const;

 private:
  std::string kind_ = "skin_touch";
  SkinTouchDataset data_;
  std::shared_ptr<const KinematicPath> path_;
  double sigma_m_ = 1.0;
  LossOptions loss_;
  std::unique_ptr<RobotModel> truth_;
};

}  // namespace calib
