// The builder of every kind whose samples say "a point at the end of a
// kinematic path, measured in the path's start frame" (skin_touch, position,
// camera_arm): one PointResidual per sample, whitened by the sample's noise.
#pragma once

#include <Eigen/Core>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "models/kinematic_path.h"
#include "problems/losses.h"
#include "problems/noise_model.h"
#include "problems/problem_builder.h"

namespace calib {

struct PointSample {
  std::vector<double> q;                             // every model variable [rad]
  Eigen::Vector3d target = Eigen::Vector3d::Zero();  // measured point in the path's start frame [m]
  double weight = 1.0;
  NoiseModel noise;  // of the measured point [m]: what whitens its residual
  // The point's own noise when `noise` also holds the encoders' share
  // (AddEncoderNoise): what Monte Carlo draws before perturbing the angles.
  std::optional<NoiseModel> point_noise;
};

// Encoder noise of `sigma_rad` on every recorded angle added to each
// sample's noise, to first order: Sigma + sigma^2 J_q J_q^T with J_q, the
// point's derivative with respect to the path's angles, at the block values
// `values` (path.blocks() order). Samples whose noise is unstated stay so.
void AddEncoderNoise(const KinematicPath& path,
                     const std::vector<const double*>& values,
                     double sigma_rad,
                     std::vector<PointSample>* samples);

class PointPathBuilder : public ProblemBuilder {
 public:
  // `correction_sigma_rad` > 0: errors in variables, every sample's recorded
  // angles corrected by a block of its own with this encoder prior
  // (CorrectedPointCost); 0: the angles are taken as recorded.
  PointPathBuilder(std::string kind,
                   std::shared_ptr<const KinematicPath> path,
                   std::vector<PointSample> samples,
                   LossOptions loss,
                   double correction_sigma_rad = 0);

  const std::string& kind() const override { return kind_; }
  int num_samples() const override { return static_cast<int>(samples_.size()); }
  void AddResidualBlocks(const MutableBlocks& blocks,
                         ceres::Problem* problem,
                         std::vector<ceres::ResidualBlockId>* ids,
                         const ResidualOptions& options) const override;
  int NuisanceSize() const override;
  bool noise_stated() const override;
  // The median over the samples of each one's equivalent sigma.
  double equivalent_sigma_m() const override;
  Eigen::MatrixXd ResidualToMetres(int sample) const override;
  std::vector<double> SampleErrors(const ConstBlocks& values) const override;
  std::vector<Eigen::Vector3d> PredictPoints(const ConstBlocks& values,
                                             const std::vector<std::vector<double>>& q) const override;
  std::unique_ptr<ProblemBuilder> Subset(const std::vector<int>& indices) const override;
  std::unique_ptr<ProblemBuilder> Resampled(const ConstBlocks& truth,
                                            double encoder_sigma_rad,
                                            std::mt19937_64* rng) const override;
  std::vector<PathJoint> path() const override;
  const KinematicPath* MeasuredPath() const override { return path_.get(); }
  std::vector<std::vector<double>> Configurations() const override;

  // End-of-path position in its start frame [m]; q: all model variables.
  Eigen::Vector3d Predict(const ConstBlocks& values, const std::vector<double>& q) const;
  const std::vector<PointSample>& samples() const { return samples_; }
  const KinematicPath& kinematic_path() const { return *path_; }

 protected:
  std::string kind_;
  std::shared_ptr<const KinematicPath> path_;
  std::vector<PointSample> samples_;
  LossOptions loss_;
  double correction_sigma_rad_ = 0;
};

}  // namespace calib
