#include "problems/noise_model.h"

#include <Eigen/Cholesky>
#include <Eigen/LU>
#include <cmath>

namespace calib {

NoiseModel NoiseModel::Isotropic(double sigma, int dim) {
  return NoiseModel(Eigen::MatrixXd::Identity(dim, dim) * sigma, true);
}

NoiseModel NoiseModel::PerAxis(const Eigen::VectorXd& sigma) {
  return NoiseModel(Eigen::MatrixXd(sigma.asDiagonal()), true);
}

NoiseModel NoiseModel::FromCovariance(const Eigen::MatrixXd& covariance) {
  if (covariance.rows() == 3) {
    // The fixed-size factorisation, as the point residuals always used.
    const Eigen::Matrix3d c = covariance;
    return NoiseModel(Eigen::MatrixXd(Eigen::Matrix3d(c.llt().matrixL())), true);
  }
  return NoiseModel(Eigen::MatrixXd(covariance.llt().matrixL()), true);
}

NoiseModel NoiseModel::Unstated(int dim) { return NoiseModel(Eigen::MatrixXd::Identity(dim, dim), false); }

Eigen::MatrixXd NoiseModel::SqrtCovariance(double weight) const { return sqrt_covariance_ / std::sqrt(weight); }

Eigen::MatrixXd NoiseModel::SqrtInformation(double weight) const { return SqrtCovariance(weight).inverse(); }

double NoiseModel::EquivalentSigma() const {
  const Eigen::VectorXd d = sqrt_covariance_.diagonal();
  const bool isotropic = sqrt_covariance_.isDiagonal(0.0) && (d.array() == d[0]).all();
  if (isotropic) return d[0];
  return std::sqrt((sqrt_covariance_ * sqrt_covariance_.transpose()).trace() / dim());
}

}  // namespace calib
