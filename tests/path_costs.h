// Single residual blocks of the path kinds, as their builders make them, for
// the derivative tests: the chain rule, autodiff of the whole chain or
// numeric differences of the kind's one equation (problems/path_cost.h); and
// a cost's Jacobian probed against numeric differences.
#pragma once

#include <ceres/cost_function.h>
#include <ceres/gradient_checker.h>

#include <Eigen/Core>
#include <algorithm>
#include <memory>
#include <vector>

#include "problems/closed_loop/closed_loop_kind.h"
#include "problems/planar/planar_kind.h"
#include "problems/point/point_kind.h"

namespace calib::test {

inline std::unique_ptr<ceres::CostFunction> PointCost(std::shared_ptr<const KinematicPath> path,
                                                      const std::vector<double>& q,
                                                      const Eigen::Vector3d& target,
                                                      const Eigen::Matrix3d& whitening,
                                                      Derivatives derivatives = Derivatives::kChainRule,
                                                      double correction_sigma_rad = 0) {
  const PointSample s(q, target, 1.0, NoiseModel());
  return std::unique_ptr<ceres::CostFunction>(MakePathCost(
      SampleResidualData(std::make_shared<const PointKind>(), std::move(path), s, whitening, correction_sigma_rad),
      derivatives));
}

// Parameter blocks: the path's, then the plane's normal (3) and offset (1).
inline std::unique_ptr<ceres::CostFunction> PlaneCost(std::shared_ptr<const KinematicPath> path,
                                                      const std::vector<double>& q,
                                                      double distance_m,
                                                      double whitening,
                                                      Derivatives derivatives = Derivatives::kChainRule) {
  PlanarKind kind;
  kind.planes.push_back(Plane{"plane"});
  const PlaneSample s(q, 0, distance_m, 1.0, NoiseModel::Unstated(1));
  return std::unique_ptr<ceres::CostFunction>(
      MakePathCost(SampleResidualData(std::make_shared<const PlanarKind>(kind),
                                      std::move(path),
                                      s,
                                      Eigen::MatrixXd::Constant(1, 1, whitening)),
                   derivatives));
}

// Parameter blocks: the path's, then the (unknown) contact point (3).
inline std::unique_ptr<ceres::CostFunction> ContactCost(std::shared_ptr<const KinematicPath> path,
                                                        const std::vector<double>& q,
                                                        const Eigen::Vector3d& offset,
                                                        const Eigen::Matrix3d& whitening,
                                                        Derivatives derivatives = Derivatives::kChainRule) {
  ClosedLoopKind kind;
  kind.groups.push_back(ContactGroup{"contact"});
  kind.own_of_group = {0};
  ContactSample s;
  s.q = q;
  s.offset = offset;
  return std::unique_ptr<ceres::CostFunction>(MakePathCost(
      SampleResidualData(std::make_shared<const ClosedLoopKind>(kind), std::move(path), s, whitening), derivatives));
}

// GradientChecker's probe of `cost` at `params`: the largest |J| and the
// largest gap to numeric differences (GradientChecker's are Ridders'
// extrapolations, first step and tolerances from `options`), over every block. (Probe's own
// verdict is relative per entry and fails on entries that are zero up to
// round-off; the tests compare `worst` absolutely against `scale`.)
inline ceres::GradientChecker::ProbeResults ProbeAgainstNumeric(
    ceres::CostFunction& cost,
    const std::vector<const double*>& params,
    double* scale,
    double* worst,
    const ceres::NumericDiffOptions& options = ceres::NumericDiffOptions()) {
  ceres::GradientChecker checker(&cost, static_cast<const std::vector<const ceres::Manifold*>*>(nullptr), options);
  ceres::GradientChecker::ProbeResults results;
  checker.Probe(params.data(), 1e-7, &results);
  *scale = *worst = 0;
  for (size_t b = 0; b < results.jacobians.size(); ++b) {
    *scale = std::max(*scale, results.jacobians[b].cwiseAbs().maxCoeff());
    *worst = std::max(*worst, (results.jacobians[b] - results.numeric_jacobians[b]).cwiseAbs().maxCoeff());
  }
  return results;
}

}  // namespace calib::test
