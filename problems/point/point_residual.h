// Point residual at the end of a kinematic path: the skin-touch point residual
// (seed 000, eq. 3, as a least-squares block) and any measured point position.
//
//   r = W (p_e(Phi, theta) - p_s)          [3, whitened, unitless]
//
// W: the square-root information of the measurement, sqrt(w) / sigma I for
// isotropic noise, chol(Sigma)^-1 for a stereo point whose depth is noisier.
//
// p_e: origin of the path's end frame expressed in its start frame; for a
// self-touch the floating-base chain taxel -> reversed touched arm -> touching
// arm -> fingertip, p_s the mean position of the activated taxels in the
// touched link's frame [m]. Parameter blocks: those of KinematicPath::blocks():
// the 4 DH values [a, d, alpha, offset] of each joint on the path, and a
// translation (3) and unit quaternion (4: x y z w) for each frame at its ends. Joint
// angles theta are data (rad): only the path's own, KinematicPath::Variables()
// order. The 3-vector difference, not its norm, keeps the derivative defined
// at exact contact.
#pragma once

#include <ceres/dynamic_autodiff_cost_function.h>
#include <ceres/dynamic_numeric_diff_cost_function.h>

#include <Eigen/Core>
#include <memory>
#include <vector>

#include "models/kinematic_path.h"
#include "problems/point/path_jacobian.h"

namespace calib {

// The residual as Ceres evaluates it: value and Jacobians by the chain rule
// across the path (problems/point/path_jacobian.h), jets only inside each
// step. PointResidual below is the same equation as a plain functor, for
// autodiff and numeric-difference references.
class PointCost : public ceres::CostFunction {
 public:
  // `q`: all model variables; the path's are kept.
  PointCost(std::shared_ptr<const KinematicPath> path,
            const std::vector<double>& q,
            const Eigen::Vector3d& p_s,
            const Eigen::Matrix3d& whitening)
      : path_(std::move(path)), angles_(path_->LocalAngles(q)), p_s_(p_s), whitening_(whitening) {
    set_num_residuals(3);
    for (int size : path_->block_sizes()) mutable_parameter_block_sizes()->push_back(size);
  }

  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override {
    const Eigen::Vector3d p = PathPointJacobians(*path_, parameters, angles_, jacobians);
    Eigen::Map<Eigen::Vector3d> r(residuals);
    r = whitening_ * (p - p_s_);
    if (jacobians == nullptr) return true;
    const std::vector<int>& sizes = path_->block_sizes();
    for (size_t b = 0; b < sizes.size(); ++b) {
      if (jacobians[b] == nullptr) continue;
      Eigen::Map<Eigen::Matrix<double, 3, Eigen::Dynamic, Eigen::RowMajor>> J(jacobians[b], 3, sizes[b]);
      J = (whitening_ * J).eval();
    }
    return true;
  }

 private:
  std::shared_ptr<const KinematicPath> path_;
  PathAngles angles_;  // the sample's joint angles with their sines and cosines
  Eigen::Vector3d p_s_;
  Eigen::Matrix3d whitening_;
};

// Errors in variables: the same point residual with the sample's recorded
// joint angles corrected by a block of its own, delta (the path's angles,
// Variables() order, [rad]), and the encoder prior on the correction:
//
//   r = [ W (p_e(Phi, theta + delta) - p_s) ;  delta / sigma_q ]   [3 + k]
//
// Parameter blocks: the path's, then delta. The angle derivative comes from
// the same chain-rule pass (d p / d theta_j = d p / d offset_j).
class CorrectedPointCost : public ceres::CostFunction {
 public:
  CorrectedPointCost(std::shared_ptr<const KinematicPath> path,
                     const std::vector<double>& q,
                     const Eigen::Vector3d& p_s,
                     const Eigen::Matrix3d& whitening,
                     double sigma_q_rad)
      : path_(std::move(path)),
        q_(path_->LocalAngles(q)),
        p_s_(p_s),
        whitening_(whitening),
        sigma_q_(sigma_q_rad),
        num_blocks_(static_cast<int>(path_->block_sizes().size())) {
    const int k = static_cast<int>(q_.size());
    set_num_residuals(3 + k);
    for (int size : path_->block_sizes()) mutable_parameter_block_sizes()->push_back(size);
    mutable_parameter_block_sizes()->push_back(k);
  }

  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override {
    const int k = static_cast<int>(q_.size());
    const double* delta = parameters[num_blocks_];
    std::vector<double> q = q_;
    for (int j = 0; j < k; ++j) q[j] += delta[j];
    const PathAngles angles(std::move(q));
    thread_local std::vector<double> angle_jacobian;
    angle_jacobian.resize(3 * static_cast<size_t>(k));
    const bool want_angles = jacobians != nullptr && jacobians[num_blocks_] != nullptr;
    const Eigen::Vector3d p =
        PathPointJacobians(*path_, parameters, angles, jacobians, want_angles ? angle_jacobian.data() : nullptr);
    Eigen::Map<Eigen::Vector3d> point_rows(residuals);
    point_rows = whitening_ * (p - p_s_);
    for (int j = 0; j < k; ++j) residuals[3 + j] = delta[j] / sigma_q_;
    if (jacobians == nullptr) return true;
    const std::vector<int>& sizes = path_->block_sizes();
    using RowMajor = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;
    for (int b = 0; b < num_blocks_; ++b) {
      if (jacobians[b] == nullptr) continue;
      // PathPointJacobians filled the top 3 rows as a 3 x size block; spread
      // them over 3 + k rows (the prior rows do not depend on the path).
      Eigen::Map<RowMajor> top(jacobians[b], 3, sizes[b]);
      const RowMajor J = whitening_ * top;
      Eigen::Map<RowMajor> out(jacobians[b], 3 + k, sizes[b]);
      out.setZero();
      out.topRows(3) = J;
    }
    if (want_angles) {
      Eigen::Map<RowMajor> out(jacobians[num_blocks_], 3 + k, k);
      out.topRows(3) = whitening_ * Eigen::Map<RowMajor>(angle_jacobian.data(), 3, k);
      out.bottomRows(k) = Eigen::MatrixXd::Identity(k, k) / sigma_q_;
    }
    return true;
  }

 private:
  std::shared_ptr<const KinematicPath> path_;
  std::vector<double> q_;  // recorded angles, the path's own
  Eigen::Vector3d p_s_;
  Eigen::Matrix3d whitening_;
  double sigma_q_;
  int num_blocks_;
};

struct PointResidual {
  // Derivative passes of 16 parameters: at most 4 passes for a 14-joint path.
  static constexpr int kStride = 16;

  PointResidual(std::shared_ptr<const KinematicPath> path,
                std::vector<double> q_local,
                const Eigen::Vector3d& p_s,
                const Eigen::Matrix3d& whitening)
      : path_(std::move(path)), q_(std::move(q_local)), p_s_(p_s), whitening_(whitening) {}

  template <typename T>
  bool operator()(T const* const* dh_blocks, T* residuals) const {
    std::vector<T> q(q_.size());
    for (size_t i = 0; i < q_.size(); ++i) q[i] = T(q_[i]);
    const Matrix4<T> T_link_tip = path_->EvaluateLocal<T>(dh_blocks, q.data());
    Vector3<T> e;
    for (int i = 0; i < 3; ++i) e[i] = T_link_tip(i, 3) - T(p_s_[i]);
    Eigen::Map<Vector3<T>> r(residuals);
    r = whitening_.cast<T>() * e;
    return true;
  }

  // Autodiff over the whole chain (the reference the tests hold PointCost
  // to). `q`: all model variables; the path's are kept.
  static ceres::CostFunction* Create(std::shared_ptr<const KinematicPath> path,
                                     const std::vector<double>& q,
                                     const Eigen::Vector3d& p_s,
                                     const Eigen::Matrix3d& whitening) {
    const std::vector<int> sizes = path->block_sizes();
    std::vector<double> q_local = path->LocalAngles(q);
    auto* cost = new ceres::DynamicAutoDiffCostFunction<PointResidual, kStride>(
        new PointResidual(std::move(path), std::move(q_local), p_s, whitening));
    for (int size : sizes) cost->AddParameterBlock(size);
    cost->SetNumResiduals(3);
    return cost;
  }

  // Central numeric differences of the same functor: what users of tools
  // without autodiff get (a baseline of calib bench).
  static ceres::CostFunction* CreateNumeric(std::shared_ptr<const KinematicPath> path,
                                            const std::vector<double>& q,
                                            const Eigen::Vector3d& p_s,
                                            const Eigen::Matrix3d& whitening) {
    const std::vector<int> sizes = path->block_sizes();
    std::vector<double> q_local = path->LocalAngles(q);
    auto* cost = new ceres::DynamicNumericDiffCostFunction<PointResidual, ceres::CENTRAL>(
        new PointResidual(std::move(path), std::move(q_local), p_s, whitening));
    for (int size : sizes) cost->AddParameterBlock(size);
    cost->SetNumResiduals(3);
    return cost;
  }

 private:
  std::shared_ptr<const KinematicPath> path_;
  std::vector<double> q_;
  Eigen::Vector3d p_s_;
  Eigen::Matrix3d whitening_;
};

}  // namespace calib
