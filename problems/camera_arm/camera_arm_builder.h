// Builder for "camera_arm" datasets (seed 002's cube placements): one point
// residual per placement, the cube centre predicted in the camera frame
// through the reversed neck chain and the forward arm chain, whitened by the
// stereo covariance. See camera_arm_builder.cc for the residual.
#pragma once

#include "datasets/camera_arm/camera_arm_dataset.h"
#include "problems/point/point_path_builder.h"

namespace calib {

class CameraArmBuilder : public PointPathBuilder {
 public:
  CameraArmBuilder(const DatasetSpec& spec, const RobotModel& model);
  const std::string& kind() const override { return kind_; }
  // With a stereo model: the median over the samples of sqrt(trace(Sigma) / 3),
  // an equivalent per-axis noise for reports (the residuals use each Sigma).
  double sigma_m() const override { return equivalent_sigma_m_; }
  nlohmann::json metadata() const override { return data_.common.metadata; }
  void WriteSubset(const RobotModel& model, const std::vector<int>& indices, const std::filesystem::path& dir,
                   const std::string& description) const override {
    WriteCameraArmSubset(data_, model, indices, dir, description);
  }
  const CameraArmDataset& data() const { return data_; }

 private:
  std::string kind_ = "camera_arm";
  double equivalent_sigma_m_ = 0;
  CameraArmDataset data_;
};

}  // namespace calib
