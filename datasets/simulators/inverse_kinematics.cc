#include "datasets/simulators/inverse_kinematics.h"

#include <ceres/ceres.h>

#include <cmath>

namespace calib {
namespace {

// Residual over the moving variables x (one block):
//   pose: 1e3 (p(x) - p*) [per mm], 1e3 (R(x) - R*) / sqrt(2) (9 entries; its
//         norm is 2 sin(angle / 2) * sqrt(2) ... minimal only at R = R*, unlike
//         a cross-product error, which also vanishes at 180 degrees),
//   gaze: 1e3 (c / |c| - e_z) for the target c in the camera frame: zero only
//         when the target is on the optical axis in front (a ratio x/z would
//         also vanish behind the camera), bounded so solves from far off
//         converge; |c| is never 0 for a target away from the lens,
//   then w_rest (x - x_rest) for the redundancy.
struct IkResidual {
  enum Mode { kPose, kPosition, kGaze } mode = kPose;
  KinematicPath path;
  std::vector<std::vector<double>> values;
  std::vector<double> rest;
  std::vector<int> variables;
  Eigen::Vector3d point = Eigen::Vector3d::Zero();
  Eigen::Matrix3d orientation = Eigen::Matrix3d::Identity();
  double w_task = 1e3, w_rest = 0;

  int NumResiduals() const { return (mode == kPose ? 12 : 3) + static_cast<int>(variables.size()); }
  // position: 1e3 (p(x) - p*) alone [per mm], the orientation left free.

  template <typename T>
  bool operator()(T const* const* x, T* r) const {
    const Matrix4<T> m = path.EvaluateAtAngles<T>(values, rest, variables, x[0]);
    int n = 0;
    if (mode == kPosition) {
      for (int i = 0; i < 3; ++i) r[n++] = T(w_task) * (m(i, 3) - T(point[i]));
    } else if (mode == kPose) {
      for (int i = 0; i < 3; ++i) r[n++] = T(w_task) * (m(i, 3) - T(point[i]));
      for (int i = 0; i < 3; ++i) {
        for (int j = 0; j < 3; ++j) r[n++] = T(w_task / std::sqrt(2.0)) * (m(i, j) - T(orientation(i, j)));
      }
    } else {
      // target in the camera frame: R^T (p - t)
      Vector3<T> d;
      for (int i = 0; i < 3; ++i) d[i] = T(point[i]) - m(i, 3);
      const Vector3<T> c = m.template topLeftCorner<3, 3>().transpose() * d;
      using std::sqrt;
      const T norm = sqrt(c.squaredNorm());
      r[n++] = T(w_task) * c[0] / norm;
      r[n++] = T(w_task) * c[1] / norm;
      r[n++] = T(w_task) * (c[2] / norm - T(1));
    }
    for (size_t k = 0; k < variables.size(); ++k) r[n++] = T(w_rest) * (x[0][k] - T(rest[variables[k]]));
    return true;
  }
};

void Solve(const IkResidual& functor, const RobotModel& model, const IkOptions& options, std::vector<double>* x) {
  std::vector<double> lower, upper;
  for (int v : functor.variables) {
    lower.push_back(model.variables[v].lower + options.limit_margin_rad);
    upper.push_back(model.variables[v].upper - options.limit_margin_rad);
  }
  SolveBoundedLeastSquares(functor, functor.NumResiduals(), lower, upper, options.max_iterations, 1e-16, x);
}

IkResidual MakeFunctor(const RobotModel& model,
                       const IkSetup& setup,
                       IkResidual::Mode mode,
                       const Eigen::Vector3d& point) {
  IkResidual f;
  f.mode = mode;
  f.point = point;
  f.path = setup.path;
  f.values = setup.path.BlockValues(model);
  f.rest = setup.rest;
  f.variables = setup.variables;
  return f;
}

// Solve with the pull towards rest (the redundancy), then polish without it so
// that the task is met exactly from that posture.
std::vector<double> TwoStage(IkResidual f, const RobotModel& model, const IkOptions& options) {
  std::vector<double> x;
  for (int v : f.variables) x.push_back(f.rest[v]);
  f.w_rest = options.rest_weight;
  Solve(f, model, options, &x);
  f.w_rest = 0;
  Solve(f, model, options, &x);
  std::vector<double> q = f.rest;
  for (size_t k = 0; k < x.size(); ++k) q[f.variables[k]] = x[k];
  return q;
}

}  // namespace

IkResult SolvePose(const RobotModel& model,
                   const IkSetup& setup,
                   const Eigen::Vector3d& position,
                   const Eigen::Matrix3d& orientation,
                   const IkOptions& options) {
  IkResidual f = MakeFunctor(model, setup, IkResidual::kPose, position);
  f.orientation = orientation;
  IkResult r;
  // A start can sit on the symmetric saddle half a turn away about the last
  // axis, or in a local minimum; the retries turn the rest posture's last
  // joint, then its first (a fixed sequence, so the answer stays a function of
  // the target).
  // Then the first joint is turned a little either way.
  std::vector<std::pair<double, double>> starts;
  for (double base : {0.0, 0.3, -0.3}) {
    for (double turn : {0.0, M_PI / 2, -M_PI / 2}) starts.emplace_back(base, turn);
  }
  for (const auto& [base, turn] : starts) {
    IkResidual g = f;
    g.rest[setup.variables.front()] += base;
    g.rest[setup.variables.back()] += turn;
    r.q = TwoStage(g, model, options);
    const Eigen::Matrix4d m = setup.path.Evaluate(model, r.q.data());
    r.position_error_m = (m.topRightCorner<3, 1>() - position).norm();
    r.orientation_error_rad =
        Eigen::AngleAxisd(Eigen::Matrix3d(m.topLeftCorner<3, 3>().transpose() * orientation)).angle();
    r.success = r.position_error_m < options.position_tolerance_m &&
                r.orientation_error_rad < options.orientation_tolerance_rad;
    if (r.success) break;
  }
  return r;
}

IkResult SolvePosition(const RobotModel& model,
                       const IkSetup& setup,
                       const Eigen::Vector3d& position,
                       const IkOptions& options) {
  IkResult r;
  r.q = TwoStage(MakeFunctor(model, setup, IkResidual::kPosition, position), model, options);
  r.position_error_m = (setup.path.Evaluate(model, r.q.data()).topRightCorner<3, 1>() - position).norm();
  r.success = r.position_error_m < options.position_tolerance_m;
  return r;
}

IkResult SolveGaze(const RobotModel& model,
                   const IkSetup& setup,
                   const Eigen::Vector3d& target,
                   const IkOptions& options) {
  IkResult r;
  r.q = TwoStage(MakeFunctor(model, setup, IkResidual::kGaze, target), model, options);
  const Eigen::Matrix4d m = setup.path.Evaluate(model, r.q.data());
  const Eigen::Vector3d c = m.topLeftCorner<3, 3>().transpose() * (target - m.topRightCorner<3, 1>());
  r.orientation_error_rad = std::atan2(std::hypot(c.x(), c.y()), c.z());
  r.success =
      c.z() > 0 && std::abs(c.x() / c.z()) < options.gaze_tolerance && std::abs(c.y() / c.z()) < options.gaze_tolerance;
  return r;
}

}  // namespace calib
