// Closed-loop contact residual: a contact held while the joints move. The
// touching point (a fingertip, the other palm), expressed in the touched
// frame (a skin link, the other hand, the root for a point fixed in the
// world), must sit on the contact group's point c_g, fixed in that frame:
//
//   r = W (p_e(Phi, theta) - c_g - o)      [3, whitened, unitless]
//
// o: the measured offset, zero for a held contact (synthetic data for Monte
// Carlo put noise there).
// p_e as in problems/point/point_residual.h (the path from the touched frame
// to the touching frame; parameter blocks KinematicPath::blocks()); c_g [m]
// the group's own parameter block (3), estimated with the robot (or held when
// the contact is known). W: sqrt(w)/sigma I, sigma how well the contact is
// held (taxel spread, finger compliance). Jacobian with respect to c_g: -W.
#pragma once

#include <ceres/dynamic_autodiff_cost_function.h>
#include <ceres/dynamic_numeric_diff_cost_function.h>

#include <Eigen/Core>
#include <memory>
#include <vector>

#include "models/kinematic_path.h"
#include "problems/point/path_jacobian.h"

namespace calib {

// As Ceres evaluates it: the path by the chain rule across links
// (problems/point/path_jacobian.h); the contact block last.
class ContactCost : public ceres::CostFunction {
 public:
  // `q`: all model variables; the path's are kept.
  ContactCost(std::shared_ptr<const KinematicPath> path,
              const std::vector<double>& q,
              const Eigen::Vector3d& offset,
              const Eigen::Matrix3d& whitening)
      : path_(std::move(path)), angles_(path_->LocalAngles(q)), offset_(offset), whitening_(whitening) {
    set_num_residuals(3);
    for (int size : path_->block_sizes()) mutable_parameter_block_sizes()->push_back(size);
    mutable_parameter_block_sizes()->push_back(3);
  }

  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override {
    const std::vector<int>& sizes = path_->block_sizes();
    const size_t contact = sizes.size();
    const Eigen::Vector3d p = PathPointJacobians(*path_, parameters, angles_, jacobians);
    const Eigen::Map<const Eigen::Vector3d> c(parameters[contact]);
    Eigen::Map<Eigen::Vector3d> r(residuals);
    r = whitening_ * (p - c - offset_);
    if (jacobians == nullptr) return true;
    for (size_t b = 0; b < sizes.size(); ++b) {
      if (jacobians[b] == nullptr) continue;
      Eigen::Map<Eigen::Matrix<double, 3, Eigen::Dynamic, Eigen::RowMajor>> J(jacobians[b], 3, sizes[b]);
      J = (whitening_ * J).eval();
    }
    if (jacobians[contact]) {
      Eigen::Map<Eigen::Matrix<double, 3, 3, Eigen::RowMajor>> Jc(jacobians[contact]);
      Jc = -whitening_;
    }
    return true;
  }

 private:
  std::shared_ptr<const KinematicPath> path_;
  PathAngles angles_;
  Eigen::Vector3d offset_;
  Eigen::Matrix3d whitening_;
};

// The same equation as a plain functor over every block (path blocks, then
// the contact), for the autodiff and numeric-difference references.
struct ContactResidual {
  static constexpr int kStride = 16;

  ContactResidual(std::shared_ptr<const KinematicPath> path,
                  std::vector<double> q_local,
                  const Eigen::Vector3d& offset,
                  const Eigen::Matrix3d& whitening)
      : path_(std::move(path)), q_(std::move(q_local)), offset_(offset), whitening_(whitening) {}

  template <typename T>
  bool operator()(T const* const* blocks, T* residuals) const {
    std::vector<T> q(q_.size());
    for (size_t i = 0; i < q_.size(); ++i) q[i] = T(q_[i]);
    const Matrix4<T> T_touched_touching = path_->EvaluateLocal<T>(blocks, q.data());
    const T* c = blocks[path_->block_sizes().size()];
    Vector3<T> e;
    for (int i = 0; i < 3; ++i) e[i] = T_touched_touching(i, 3) - c[i] - T(offset_[i]);
    Eigen::Map<Vector3<T>> r(residuals);
    r = whitening_.cast<T>() * e;
    return true;
  }

  static ceres::CostFunction* Create(std::shared_ptr<const KinematicPath> path,
                                     const std::vector<double>& q,
                                     const Eigen::Vector3d& offset,
                                     const Eigen::Matrix3d& whitening) {
    const std::vector<int> sizes = path->block_sizes();
    std::vector<double> q_local = path->LocalAngles(q);
    auto* cost = new ceres::DynamicAutoDiffCostFunction<ContactResidual, kStride>(
        new ContactResidual(std::move(path), std::move(q_local), offset, whitening));
    for (int size : sizes) cost->AddParameterBlock(size);
    cost->AddParameterBlock(3);
    cost->SetNumResiduals(3);
    return cost;
  }

  static ceres::CostFunction* CreateNumeric(std::shared_ptr<const KinematicPath> path,
                                            const std::vector<double>& q,
                                            const Eigen::Vector3d& offset,
                                            const Eigen::Matrix3d& whitening) {
    const std::vector<int> sizes = path->block_sizes();
    std::vector<double> q_local = path->LocalAngles(q);
    auto* cost = new ceres::DynamicNumericDiffCostFunction<ContactResidual, ceres::CENTRAL>(
        new ContactResidual(std::move(path), std::move(q_local), offset, whitening));
    for (int size : sizes) cost->AddParameterBlock(size);
    cost->AddParameterBlock(3);
    cost->SetNumResiduals(3);
    return cost;
  }

 private:
  std::shared_ptr<const KinematicPath> path_;
  std::vector<double> q_;
  Eigen::Vector3d offset_;
  Eigen::Matrix3d whitening_;
};

}  // namespace calib
