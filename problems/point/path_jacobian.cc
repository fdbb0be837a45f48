#include "problems/point/path_jacobian.h"

#include <ceres/jet.h>

#include <vector>

namespace calib {
namespace {

// d(M(x) u)/dx for a step whose transform `transform` takes the N values x.
template <int N, typename F>
Eigen::Matrix<double, 3, N> LocalJacobian(const F& transform, const Eigen::Vector3d& u) {
  using Jet = ceres::Jet<double, N>;
  const Matrix4<Jet> A = transform();
  Eigen::Matrix<double, 3, N> J;
  for (int i = 0; i < 3; ++i) {
    const Jet v = A(i, 0) * u[0] + A(i, 1) * u[1] + A(i, 2) * u[2] + A(i, 3);
    J.row(i) = v.v.transpose();
  }
  return J;
}

}  // namespace

Eigen::Vector3d PathPointJacobians(const KinematicPath& path,
                                   const double* const* values,
                                   const double* q_local,
                                   double* const* jacobians) {
  const std::vector<PathStep>& steps = path.steps();
  const size_t n = steps.size();
  // Scratch per thread: residuals are evaluated concurrently with num_threads > 1.
  thread_local std::vector<Eigen::Matrix4d> M;
  thread_local std::vector<Eigen::Vector3d> u;
  M.resize(n);
  u.resize(n + 1);
  u[n].setZero();  // the end frame's origin, in the end frame
  for (size_t k = n; k-- > 0;) {
    M[k] = path.StepTransform<double>(steps[k], values, q_local, true);
    u[k] = M[k].topLeftCorner<3, 3>() * u[k + 1] + M[k].topRightCorner<3, 1>();
  }
  if (jacobians == nullptr) return u[0];
  const std::vector<int>& sizes = path.block_sizes();
  for (size_t b = 0; b < sizes.size(); ++b) {
    if (jacobians[b]) Eigen::Map<Eigen::MatrixXd>(jacobians[b], 3, sizes[b]).setZero();
  }
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();  // rotation of the steps before k
  for (size_t k = 0; k < n; ++k) {
    const PathStep& s = steps[k];
    if (s.kind == PathStep::kLink) {
      const int b = path.LocalBlock(s.block);
      if (jacobians[b]) {
        using Jet = ceres::Jet<double, 4>;
        const Eigen::Matrix<double, 3, 4> J = LocalJacobian<4>(
            [&] {
              Jet p[4];
              for (int i = 0; i < 4; ++i) p[i] = Jet(values[b][i], i);
              return KinematicPath::LinkTransform<Jet>(s, p, Jet(q_local[s.local_variable]));
            },
            u[k + 1]);
        Eigen::Map<Eigen::Matrix<double, 3, 4, Eigen::RowMajor>>(jacobians[b]) += R * J;
      }
    } else if (s.kind == PathStep::kFrame) {
      const int bt = path.LocalBlock(s.block), br = path.LocalBlock(s.block + 1);
      if (jacobians[bt] || jacobians[br]) {
        using Jet = ceres::Jet<double, 7>;
        const Eigen::Matrix<double, 3, 7> J = LocalJacobian<7>(
            [&] {
              Jet t[3], r[4];
              for (int i = 0; i < 3; ++i) t[i] = Jet(values[bt][i], i);
              for (int i = 0; i < 4; ++i) r[i] = Jet(values[br][i], 3 + i);
              return KinematicPath::FrameTransform<Jet>(s, t, r);
            },
            u[k + 1]);
        if (jacobians[bt])
          Eigen::Map<Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(jacobians[bt]) += R * J.leftCols<3>();
        if (jacobians[br])
          Eigen::Map<Eigen::Matrix<double, 3, 4, Eigen::RowMajor>>(jacobians[br]) += R * J.rightCols<4>();
      }
    }
    R = R * M[k].topLeftCorner<3, 3>();
  }
  return u[0];
}

}  // namespace calib
