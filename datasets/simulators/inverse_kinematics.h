// Inverse kinematics for the hand-eye protocol of seed 002: the arm to a hand
// position with a fixed orientation, its redundancy resolved as a function of
// the target (every solve starts at the same rest posture and is pulled
// towards it), and the neck pointing the camera's optical axis at a point.
// Solved with Ceres on whatever model the caller holds (nominal or true).
#pragma once

#include <ceres/ceres.h>

#include <Eigen/Core>
#include <vector>

#include "models/kinematic_path.h"
#include "models/robot_model.h"

namespace calib {

// Minimises |functor(x)|^2 over one block x within [lower, upper] by LM with
// dense QR: the solve every IK here (and the self-touch solver) runs.
// Function and gradient tolerance `tolerance`, parameter tolerance 10x that.
template <typename Functor>
void SolveBoundedLeastSquares(Functor functor,
                              int num_residuals,
                              const std::vector<double>& lower,
                              const std::vector<double>& upper,
                              int max_iterations,
                              double tolerance,
                              std::vector<double>* x) {
  ceres::Problem problem;
  auto* cost = new ceres::DynamicAutoDiffCostFunction<Functor, 8>(new Functor(std::move(functor)));
  cost->AddParameterBlock(static_cast<int>(x->size()));
  cost->SetNumResiduals(num_residuals);
  problem.AddResidualBlock(cost, nullptr, x->data());
  for (size_t k = 0; k < x->size(); ++k) {
    problem.SetParameterLowerBound(x->data(), static_cast<int>(k), lower[k]);
    problem.SetParameterUpperBound(x->data(), static_cast<int>(k), upper[k]);
  }
  ceres::Solver::Options o;
  o.linear_solver_type = ceres::DENSE_QR;
  o.max_num_iterations = max_iterations;
  o.function_tolerance = tolerance;
  o.gradient_tolerance = tolerance;
  o.parameter_tolerance = 10 * tolerance;
  o.logging_type = ceres::SILENT;
  ceres::Solver::Summary summary;
  ceres::Solve(o, &problem, &summary);
}

struct IkOptions {
  double position_tolerance_m = 1e-6;
  double orientation_tolerance_rad = 1e-5;
  double gaze_tolerance = 1e-6;    // |x/z|, |y/z| of the target in the camera frame
  double rest_weight = 1e-2;       // pull towards the rest posture [1/rad, vs 1/mm for position]
  double limit_margin_rad = 0.02;  // solutions keep this far from the limits
  int max_iterations = 200;
};

struct IkResult {
  bool success = false;
  std::vector<double> q;  // all model variables
  double position_error_m = 0;
  double orientation_error_rad = 0;
};

// What an IK solve moves and from where: `variables` of the posture `rest`
// (all the model's variables; every solve starts there and the redundancy is
// pulled towards it), so that the end frame of `path` (root -> hand or
// camera) meets the task.
struct IkSetup {
  KinematicPath path;
  std::vector<int> variables;
  std::vector<double> rest;
};

// Moves the setup's variables so that path's end frame reaches `position`
// with rotation `orientation` (root frame).
IkResult SolvePose(const RobotModel& model,
                   const IkSetup& setup,
                   const Eigen::Vector3d& position,
                   const Eigen::Matrix3d& orientation,
                   const IkOptions& options);

// The same for the position alone (the orientation left to the redundancy,
// resolved towards `rest`).
IkResult SolvePosition(const RobotModel& model,
                       const IkSetup& setup,
                       const Eigen::Vector3d& position,
                       const IkOptions& options);

// Moves the setup's variables so that `target` (root frame) lies on the
// optical axis (z) of path's end frame (root -> camera), in front of it.
IkResult SolveGaze(const RobotModel& model,
                   const IkSetup& setup,
                   const Eigen::Vector3d& target,
                   const IkOptions& options);

}  // namespace calib
