#include "problems/rotation_manifold.h"

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>

namespace calib {

RotationManifold::RotationManifold(const std::vector<int>& fixed) {
  for (int c = 0; c < 3; ++c) {
    if (std::find(fixed.begin(), fixed.end(), c) == fixed.end()) free_.push_back(c);
  }
}

bool RotationManifold::Plus(const double* x, const double* delta, double* out) const {
  Eigen::Vector3d d = Eigen::Vector3d::Zero();
  for (size_t k = 0; k < free_.size(); ++k) d[free_[k]] = delta[k];
  const double angle = d.norm();
  Eigen::Quaterniond q_d = Eigen::Quaterniond::Identity();
  if (angle > 0) q_d = Eigen::Quaterniond(Eigen::AngleAxisd(angle, d / angle));
  const Eigen::Quaterniond q = (q_d * Eigen::Quaterniond(x[3], x[0], x[1], x[2])).normalized();
  out[0] = q.x();
  out[1] = q.y();
  out[2] = q.z();
  out[3] = q.w();
  return true;
}

// d(exp(d) * x)/dd at d = 0, column i: 1/2 (e_i, 0) * x, in (x, y, z, w) order.
static Eigen::Matrix<double, 4, 3> FullPlusJacobian(const double* x) {
  const Eigen::Vector3d v(x[0], x[1], x[2]);
  const double w = x[3];
  Eigen::Matrix<double, 4, 3> J;
  for (int i = 0; i < 3; ++i) {
    const Eigen::Vector3d e = Eigen::Vector3d::Unit(i);
    J.block<3, 1>(0, i) = 0.5 * (w * e + e.cross(v));
    J(3, i) = -0.5 * v[i];
  }
  return J;
}

bool RotationManifold::PlusJacobian(const double* x, double* jacobian) const {
  const Eigen::Matrix<double, 4, 3> J = FullPlusJacobian(x);
  Eigen::Map<Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>> out(jacobian, 4, free_.size());
  for (size_t k = 0; k < free_.size(); ++k) out.col(k) = J.col(free_[k]);
  return true;
}

bool RotationManifold::Minus(const double* y, const double* x, double* out) const {
  const Eigen::Quaterniond qy(y[3], y[0], y[1], y[2]), qx(x[3], x[0], x[1], x[2]);
  const Eigen::AngleAxisd aa(qy * qx.conjugate());
  const double angle = aa.angle() > M_PI ? aa.angle() - 2 * M_PI : aa.angle();
  const Eigen::Vector3d d = angle * aa.axis();
  for (size_t k = 0; k < free_.size(); ++k) out[k] = d[free_[k]];
  return true;
}

bool RotationManifold::MinusJacobian(const double* x, double* jacobian) const {
  // The columns of the full Plus Jacobian are orthogonal with norm 1/2 for a
  // unit quaternion: its pseudo-inverse is 4 J^T.
  const Eigen::Matrix<double, 4, 3> J = FullPlusJacobian(x);
  Eigen::Map<Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>> out(jacobian, free_.size(), 4);
  for (size_t k = 0; k < free_.size(); ++k) out.row(k) = 4.0 * J.col(free_[k]).transpose();
  return true;
}

}  // namespace calib
