// Point-on-plane residual: a probe point at the end of a kinematic path,
// expressed in the path's start frame, against a plane given in that frame by
// its unit normal n and offset d (the plane is n . x = d):
//
//   r = W (n . p(Phi, theta) - d - s)        [1, whitened, unitless]
//
// s: the measured signed distance of the probe from the plane (0 for a touch).
// W = sqrt(w) / sigma, sigma the noise of that distance along the normal [m].
// Parameter blocks: those of KinematicPath::blocks(), then the plane's normal
// (3, unit vector on ceres::SphereManifold<3>) and offset (1) [m]. Joint angles
// theta are data: the path's own, KinematicPath::Variables() order.
#pragma once

#include <ceres/dynamic_autodiff_cost_function.h>
#include <ceres/dynamic_numeric_diff_cost_function.h>

#include <memory>
#include <vector>

#include "models/kinematic_path.h"
#include "problems/point/path_jacobian.h"

namespace calib {

// The residual as Ceres evaluates it: the probe point and its Jacobians by
// the chain rule across the path, then r = W (n . p - d - s) and
//   dr/dpath = W n^T dp/dpath,  dr/dn = W p^T,  dr/dd = -W.
// PlaneResidual below is the same equation as a plain functor (references).
class PlaneCost : public ceres::CostFunction {
 public:
  PlaneCost(std::shared_ptr<const KinematicPath> path, const std::vector<double>& q, double distance, double whitening)
      : path_(std::move(path)), angles_(path_->LocalAngles(q)), distance_(distance), whitening_(whitening) {
    set_num_residuals(1);
    for (int size : path_->block_sizes()) mutable_parameter_block_sizes()->push_back(size);
    mutable_parameter_block_sizes()->push_back(3);
    mutable_parameter_block_sizes()->push_back(1);
  }

  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override {
    const size_t k = path_->blocks().size();
    const std::vector<int>& sizes = path_->block_sizes();
    // The point's 3 x size Jacobians go into scratch, then are projected on n.
    thread_local std::vector<std::vector<double>> point_jacobians;
    thread_local std::vector<double*> pointers;
    pointers.assign(k, nullptr);
    if (jacobians) {
      point_jacobians.resize(k);
      for (size_t b = 0; b < k; ++b) {
        if (jacobians[b] == nullptr) continue;
        point_jacobians[b].resize(3 * sizes[b]);
        pointers[b] = point_jacobians[b].data();
      }
    }
    const Eigen::Vector3d p = PathPointJacobians(*path_, parameters, angles_, jacobians ? pointers.data() : nullptr);
    const Eigen::Map<const Eigen::Vector3d> n(parameters[k]);
    residuals[0] = whitening_ * (n.dot(p) - parameters[k + 1][0] - distance_);
    if (jacobians == nullptr) return true;
    for (size_t b = 0; b < k; ++b) {
      if (jacobians[b] == nullptr) continue;
      const Eigen::Map<const Eigen::Matrix<double, 3, Eigen::Dynamic, Eigen::RowMajor>> J(pointers[b], 3, sizes[b]);
      Eigen::Map<Eigen::Matrix<double, 1, Eigen::Dynamic>>(jacobians[b], sizes[b]) = whitening_ * n.transpose() * J;
    }
    if (jacobians[k]) {
      Eigen::Map<Eigen::RowVector3d> dn(jacobians[k]);
      dn = whitening_ * p.transpose();
    }
    if (jacobians[k + 1]) jacobians[k + 1][0] = -whitening_;
    return true;
  }

 private:
  std::shared_ptr<const KinematicPath> path_;
  PathAngles angles_;  // the sample's joint angles with their sines and cosines
  double distance_;
  double whitening_;
};

struct PlaneResidual {
  static constexpr int kStride = 16;

  PlaneResidual(std::shared_ptr<const KinematicPath> path,
                std::vector<double> q_local,
                double distance,
                double whitening)
      : path_(std::move(path)), q_(std::move(q_local)), distance_(distance), whitening_(whitening) {}

  template <typename T>
  bool operator()(T const* const* blocks, T* residual) const {
    std::vector<T> q(q_.size());
    for (size_t i = 0; i < q_.size(); ++i) q[i] = T(q_[i]);
    const Matrix4<T> T_plane_probe = path_->EvaluateLocal<T>(blocks, q.data());
    const size_t k = path_->blocks().size();
    const T* n = blocks[k];
    const T* d = blocks[k + 1];
    const T along = n[0] * T_plane_probe(0, 3) + n[1] * T_plane_probe(1, 3) + n[2] * T_plane_probe(2, 3);
    residual[0] = T(whitening_) * (along - d[0] - T(distance_));
    return true;
  }

  // `q`: all model variables; the path's are kept.
  static ceres::CostFunction* Create(std::shared_ptr<const KinematicPath> path,
                                     const std::vector<double>& q,
                                     double distance,
                                     double whitening) {
    const std::vector<int> sizes = path->block_sizes();
    std::vector<double> q_local = path->LocalAngles(q);
    auto* cost = new ceres::DynamicAutoDiffCostFunction<PlaneResidual, kStride>(
        new PlaneResidual(std::move(path), std::move(q_local), distance, whitening));
    for (int size : sizes) cost->AddParameterBlock(size);
    cost->AddParameterBlock(3);
    cost->AddParameterBlock(1);
    cost->SetNumResiduals(1);
    return cost;
  }

  // Central numeric differences of the same functor (a baseline).
  static ceres::CostFunction* CreateNumeric(std::shared_ptr<const KinematicPath> path,
                                            const std::vector<double>& q,
                                            double distance,
                                            double whitening) {
    const std::vector<int> sizes = path->block_sizes();
    std::vector<double> q_local = path->LocalAngles(q);
    auto* cost = new ceres::DynamicNumericDiffCostFunction<PlaneResidual, ceres::CENTRAL>(
        new PlaneResidual(std::move(path), std::move(q_local), distance, whitening));
    for (int size : sizes) cost->AddParameterBlock(size);
    cost->AddParameterBlock(3);
    cost->AddParameterBlock(1);
    cost->SetNumResiduals(1);
    return cost;
  }

 private:
  std::shared_ptr<const KinematicPath> path_;
  std::vector<double> q_;
  double distance_;
  double whitening_;
};

}  // namespace calib
