// Measurement noise as a model, not a sentinel (GTSAM's noiseModel idea): an
// isotropic sigma, one sigma per axis, or a full covariance, each turned into
// the square root of the covariance L (Sigma = L L^T) whose inverse W whitens a
// residual, r = W e. Noise that nobody stated whitens by 1 (residuals stay in
// metres) and says so, so that covariances can be scaled by the fitted variance.
#pragma once

#include <Eigen/Core>

namespace calib {

class NoiseModel {
 public:
  NoiseModel() : NoiseModel(Unstated(3)) {}
  static NoiseModel Isotropic(double sigma, int dim = 3);
  static NoiseModel PerAxis(const Eigen::VectorXd& sigma);
  static NoiseModel FromCovariance(const Eigen::MatrixXd& covariance);
  static NoiseModel Unstated(int dim = 3);

  int dim() const { return static_cast<int>(sqrt_covariance_.rows()); }
  bool stated() const { return stated_; }
  // L: whitened residual -> measurement units; L^-1 whitens. `weight` w
  // scales the information: L / sqrt(w).
  Eigen::MatrixXd SqrtCovariance(double weight = 1.0) const;
  Eigen::MatrixXd SqrtInformation(double weight = 1.0) const;
  Eigen::MatrixXd Covariance() const { return sqrt_covariance_ * sqrt_covariance_.transpose(); }
  // sqrt(trace(Sigma) / dim): one number for reports.
  double EquivalentSigma() const;

 private:
  NoiseModel(Eigen::MatrixXd sqrt_covariance, bool stated)
      : sqrt_covariance_(std::move(sqrt_covariance)), stated_(stated) {}
  Eigen::MatrixXd sqrt_covariance_;  // lower triangular
  bool stated_ = false;
};

}  // namespace calib
