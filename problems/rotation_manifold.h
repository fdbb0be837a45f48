// Unit quaternions (Eigen order x, y, z, w) with a rotation vector as tangent:
// Plus(q, d) = exp(d) * q, a rotation by |d| rad about d in the parent frame.
// Tangent coordinates listed in `fixed` are held (e.g. a camera free in yaw only).
#pragma once

#include <ceres/manifold.h>

#include <vector>

namespace calib {

class RotationManifold : public ceres::Manifold {
 public:
  explicit RotationManifold(const std::vector<int>& fixed = {});
  int AmbientSize() const override { return 4; }
  int TangentSize() const override { return static_cast<int>(free_.size()); }
  bool Plus(const double* x, const double* delta, double* x_plus_delta) const override;
  bool PlusJacobian(const double* x, double* jacobian) const override;
  bool Minus(const double* y, const double* x, double* y_minus_x) const override;
  bool MinusJacobian(const double* x, double* jacobian) const override;

 private:
  std::vector<int> free_;  // tangent coordinates (0..2) that move
};

}  // namespace calib
