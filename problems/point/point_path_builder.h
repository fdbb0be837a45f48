// Common machinery of builders whose samples are "a point at the end of a
// kinematic path, measured in the path's start frame": one PointResidual per
// sample, whitening, errors on the samples and, for simulated data, on
// held-out configurations against the true robot.
#pragma once

#include <memory>
#include <vector>

#include <Eigen/Core>

#include "models/kinematic_path.h"
#include "problems/problem_builder.h"

namespace calib {

struct PointSample {
  std::vector<double> q;      // every model variable [rad]
  Eigen::Vector3d target;     // measured point in the path's start frame [m]
  double weight = 1.0;
  // Measurement covariance [m^2] when the noise is not isotropic (a stereo
  // point); all zero: sigma^2 I.
  Eigen::Matrix3d covariance = Eigen::Matrix3d::Zero();
};

class PointPathBuilder : public ProblemBuilder {
 public:
  double sigma_m() const override { return sigma_m_; }
  bool sigma_stated() const override { return sigma_stated_; }
  int num_samples() const override { return static_cast<int>(samples_.size()); }
  std::vector<ceres::ResidualBlockId> AddResidualBlocks(RobotModel* model, ceres::Problem* problem) const override;
  Eigen::MatrixXd ResidualToMetres(int sample) const override;
  std::vector<double> SampleErrors(const RobotModel& model) const override;
  const RobotModel* truth() const override { return truth_.get(); }
  std::vector<double> HeldOutErrors(const RobotModel& model) const override;
  std::vector<PathJoint> path() const override;

  // End-of-path position in its start frame [m].
  Eigen::Vector3d Predict(const RobotModel& model, const std::vector<double>& q) const;

  // The samples as residuals see them; Monte Carlo studies replace them with
  // synthetic measurements of the same poses.
  const std::vector<PointSample>& samples() const { return samples_; }
  void SetSamples(std::vector<PointSample> samples) { samples_ = std::move(samples); }

 protected:
  // Called by the kind's constructor once its dataset is loaded. A missing
  // noise (neither job nor dataset) whitens with 1 m and is reported as not
  // stated: covariances are then scaled by the fitted variance.
  void Init(const DatasetSpec& spec,
            const RobotModel& model,
            const Attachment& from,
            const Attachment& to,
            double dataset_sigma_m,
            const std::filesystem::path& truth_file);
  std::vector<PointSample> samples_;
  std::vector<std::vector<double>> held_out_q_;

 private:
  std::shared_ptr<const KinematicPath> path_;
  double sigma_m_ = 1.0;
  bool sigma_stated_ = false;
  LossOptions loss_;
  std::unique_ptr<RobotModel> truth_;
};

}  // namespace calib
