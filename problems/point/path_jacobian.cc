#include "problems/point/path_jacobian.h"

#include <ceres/jet.h>

#include <vector>

namespace calib {
namespace {

// One step evaluated once with jets over its own N values: its double
// transform (the jets' values) into *M, and d(M(x) u)/dx into *J.
template <int N>
void JetStep(const Matrix4<ceres::Jet<double, N>>& A, const Eigen::Vector3d& u, Eigen::Matrix4d* M,
             Eigen::Matrix<double, 3, N>* J) {
  using Jet = ceres::Jet<double, N>;
  for (int i = 0; i < 3; ++i) {
    const Jet v = A(i, 0) * u[0] + A(i, 1) * u[1] + A(i, 2) * u[2] + A(i, 3);
    J->row(i) = v.v.transpose();
    for (int j = 0; j < 4; ++j) (*M)(i, j) = A(i, j).a;
  }
  M->row(3) << 0, 0, 0, 1;
}

}  // namespace

Eigen::Vector3d PathPointJacobians(const KinematicPath& path, const double* const* values, const double* q_local,
                                   double* const* jacobians) {
  const std::vector<PathStep>& steps = path.steps();
  const size_t n = steps.size();
  // Scratch per thread: residuals are evaluated concurrently with num_threads > 1.
  thread_local std::vector<Eigen::Matrix3d> rotation;  // of each step
  thread_local std::vector<Eigen::Matrix<double, 3, 7>> local;  // d(M_k u_{k+1})/dx_k
  rotation.resize(n);
  local.resize(n);
  // Backwards: u_k = M_k u_{k+1}, the end point in the frame before step k;
  // a step with values is evaluated once, with jets, giving M_k and its
  // local derivative together.
  Eigen::Vector3d u = Eigen::Vector3d::Zero();  // the end frame's origin, in the end frame
  for (size_t k = n; k-- > 0;) {
    const PathStep& s = steps[k];
    Eigen::Matrix4d M;
    bool wanted = false;
    if (jacobians && s.kind == PathStep::kLink) {
      const int b = path.LocalBlock(s.block);
      wanted = jacobians[b] != nullptr;
      if (wanted) {
        using Jet = ceres::Jet<double, 4>;
        Jet p[4];
        for (int i = 0; i < 4; ++i) p[i] = Jet(values[b][i], i);
        Eigen::Matrix<double, 3, 4> J;
        JetStep<4>(KinematicPath::LinkTransform<Jet>(s, p, Jet(q_local[s.local_variable])), u, &M, &J);
        local[k].leftCols<4>() = J;
      }
    } else if (jacobians && s.kind == PathStep::kFrame) {
      const int bt = path.LocalBlock(s.block), br = path.LocalBlock(s.block + 1);
      wanted = jacobians[bt] != nullptr || jacobians[br] != nullptr;
      if (wanted) {
        using Jet = ceres::Jet<double, 7>;
        Jet t[3], r[4];
        for (int i = 0; i < 3; ++i) t[i] = Jet(values[bt][i], i);
        for (int i = 0; i < 4; ++i) r[i] = Jet(values[br][i], 3 + i);
        Eigen::Matrix<double, 3, 7> J;
        JetStep<7>(KinematicPath::FrameTransform<Jet>(s, t, r), u, &M, &J);
        local[k] = J;
      }
    }
    if (!wanted) M = path.StepTransform<double>(s, values, q_local, true);
    rotation[k] = M.topLeftCorner<3, 3>();
    u = rotation[k] * u + M.topRightCorner<3, 1>();
  }
  if (jacobians == nullptr) return u;
  const std::vector<int>& sizes = path.block_sizes();
  for (size_t b = 0; b < sizes.size(); ++b) {
    if (jacobians[b]) Eigen::Map<Eigen::MatrixXd>(jacobians[b], 3, sizes[b]).setZero();
  }
  // Forwards: the rotation of the steps before k turns each local derivative
  // into the start frame.
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
  for (size_t k = 0; k < n; ++k) {
    const PathStep& s = steps[k];
    if (s.kind == PathStep::kLink) {
      const int b = path.LocalBlock(s.block);
      if (jacobians[b]) {
        Eigen::Map<Eigen::Matrix<double, 3, 4, Eigen::RowMajor>>(jacobians[b]) += R * local[k].leftCols<4>();
      }
    } else if (s.kind == PathStep::kFrame) {
      const int bt = path.LocalBlock(s.block), br = path.LocalBlock(s.block + 1);
      if (jacobians[bt]) {
        Eigen::Map<Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(jacobians[bt]) += R * local[k].leftCols<3>();
      }
      if (jacobians[br]) {
        Eigen::Map<Eigen::Matrix<double, 3, 4, Eigen::RowMajor>>(jacobians[br]) += R * local[k].rightCols<4>();
      }
    }
    R = R * rotation[k];
  }
  return u;
}

}  // namespace calib
