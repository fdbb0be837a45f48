#include "problems/path_jacobian.h"

#include <ceres/jet.h>

#include <cmath>
#include <limits>
#include <vector>

namespace calib {
namespace {

// sin and cos of the last value seen (NaN: none yet; a NaN value never matches).
struct TrigMemo {
  double x = std::numeric_limits<double>::quiet_NaN(), s = 0, c = 1;
  void At(double value) {
    if (value == x) return;
    x = value;
    SinCos(value, &s, &c);
  }
};

// Per step of the path being evaluated: the memo of its offset and twist.
struct LinkTrig {
  TrigMemo offset, alpha;
};

// One step evaluated once with jets over its own N values: its double
// transform (the jets' values) into *M, and d(M(x) u)/dx into *J.
template <int N>
void JetStep(const Matrix4<ceres::Jet<double, N>>& A,
             const Eigen::Vector3d& u,
             Eigen::Matrix4d* M,
             Eigen::Matrix<double, 3, N>* J) {
  using Jet = ceres::Jet<double, N>;
  for (int i = 0; i < 3; ++i) {
    const Jet v = A(i, 0) * u[0] + A(i, 1) * u[1] + A(i, 2) * u[2] + A(i, 3);
    J->row(i) = v.v.transpose();
    for (int j = 0; j < 4; ++j) (*M)(i, j) = A(i, j).a;
  }
  M->row(3) << 0, 0, 0, 1;
}

// Any other link (modified DH, Hayati, URDF origin, prismatic or fixed
// joints): jets over its N values.
template <int N>
void GenericLinkStep(const PathStep& s,
                     const double* p,
                     double q,
                     const Eigen::Vector3d& u,
                     Eigen::Matrix4d* M,
                     Eigen::Matrix<double, 3, 7>* local) {
  using Jet = ceres::Jet<double, N>;
  Jet pj[N];
  for (int i = 0; i < N; ++i) pj[i] = Jet(p[i], i);
  Eigen::Matrix<double, 3, N> J;
  JetStep<N>(KinematicPath::LinkTransform<Jet>(s, pj, Jet(q)), u, M, &J);
  local->leftCols<N>() = J;
}

void GenericLink(const PathStep& s,
                 int size,
                 const double* p,
                 double q,
                 const Eigen::Vector3d& u,
                 Eigen::Matrix4d* M,
                 Eigen::Matrix<double, 3, 7>* local) {
  WithStepBlockSize(size, [&](auto n) { GenericLinkStep<decltype(n)::value>(s, p, q, u, M, local); });
}

// The block coordinate the step's variable adds to.
int VariableColumn(const PathStep& s) {
  if (s.convention == Convention::kOrigin) return kOriginOffset;
  return s.type == JointType::kPrismatic ? kDhD : kDhOffset;
}

bool FastDhLink(const PathStep& s) {
  return s.convention == Convention::kDh && s.type == JointType::kRevolute && s.local_variable >= 0;
}

}  // namespace

PathAngles::PathAngles(std::vector<double> q_local) : q(std::move(q_local)), sin_q(q.size()), cos_q(q.size()) {
  for (size_t i = 0; i < q.size(); ++i) SinCos(q[i], &sin_q[i], &cos_q[i]);
}

void PathAngles::Assign(const std::vector<double>& q_recorded, const double* delta) {
  q = q_recorded;
  sin_q.resize(q.size());
  cos_q.resize(q.size());
  for (size_t i = 0; i < q.size(); ++i) {
    if (delta != nullptr) q[i] += delta[i];
    SinCos(q[i], &sin_q[i], &cos_q[i]);
  }
}

Eigen::Vector3d PathPointJacobians(const KinematicPath& path,
                                   const double* const* values,
                                   const PathAngles& angles,
                                   double* const* jacobians,
                                   double* angle_jacobian,
                                   const Eigen::Vector3d* end_point) {
  const std::vector<PathStep>& steps = path.steps();
  const size_t n = steps.size();
  // Scratch per thread: residuals are evaluated concurrently with num_threads > 1.
  thread_local std::vector<Eigen::Matrix3d> rotation;           // of each step
  thread_local std::vector<Eigen::Matrix<double, 3, 7>> local;  // d(M_k u_{k+1})/dx_k
  thread_local std::vector<LinkTrig> trig;  // memo per step index (keyed by value, so any path may use it)
  rotation.resize(n);
  local.resize(n);
  if (trig.size() < n) trig.resize(n);
  // Backwards: u_k = M_k u_{k+1}, the end point in the frame before step k;
  // a step with values is evaluated once, with jets, giving M_k and its
  // local derivative together.
  // The end point in the end frame (its origin unless given).
  Eigen::Vector3d u = end_point != nullptr ? *end_point : Eigen::Vector3d::Zero();
  for (size_t k = n; k-- > 0;) {
    const PathStep& s = steps[k];
    Eigen::Matrix4d M;
    bool have_m = false;  // M set by the step's own branch
    if (s.kind == PathStep::kLink && !FastDhLink(s)) {
      const int b = path.LocalBlock(s.block);
      have_m = (jacobians && jacobians[b] != nullptr) || (angle_jacobian && s.local_variable >= 0);
      if (have_m) {
        const double q = s.local_variable >= 0 ? angles.q[s.local_variable] : 0.0;
        GenericLink(s, path.block_sizes()[b], values[b], q, u, &M, &local[k]);
      }
    } else if (s.kind == PathStep::kLink) {
      const int b = path.LocalBlock(s.block);
      const double* p = values[b];
      LinkTrig& t = trig[k];
      t.offset.At(p[kDhOffset]);
      t.alpha.At(p[kDhAlpha]);
      const double sq = angles.sin_q[s.local_variable], cq = angles.cos_q[s.local_variable];
      const double st = sq * t.offset.c + cq * t.offset.s, ct = cq * t.offset.c - sq * t.offset.s;
      if ((jacobians && jacobians[b] != nullptr) || angle_jacobian) {
        // Jets over (a, d, alpha, offset); d theta / d offset = 1.
        using Jet = ceres::Jet<double, 4>;
        const Jet pj[2] = {Jet(p[kDhA], kDhA), Jet(p[kDhD], kDhD)};
        Jet sj(st), cj(ct), saj(t.alpha.s), caj(t.alpha.c);
        sj.v[kDhOffset] = ct;
        cj.v[kDhOffset] = -st;
        saj.v[kDhAlpha] = t.alpha.c;
        caj.v[kDhAlpha] = -t.alpha.s;
        Eigen::Matrix<double, 3, 4> J;
        JetStep<4>(KinematicPath::LinkTransformTrig<Jet>(s, pj, sj, cj, saj, caj), u, &M, &J);
        local[k].leftCols<4>() = J;
      } else {
        M = KinematicPath::LinkTransformTrig<double>(s, p, st, ct, t.alpha.s, t.alpha.c);
      }
      have_m = true;
    } else if (jacobians && s.kind == PathStep::kFrame) {
      const int bt = path.LocalBlock(s.block), br = path.LocalBlock(s.block + 1);
      have_m = jacobians[bt] != nullptr || jacobians[br] != nullptr;
      if (have_m) {
        using Jet = ceres::Jet<double, 7>;
        Jet t[3], r[4];
        for (int i = 0; i < 3; ++i) t[i] = Jet(values[bt][i], i);
        for (int i = 0; i < 4; ++i) r[i] = Jet(values[br][i], 3 + i);
        Eigen::Matrix<double, 3, 7> J;
        JetStep<7>(KinematicPath::FrameTransform<Jet>(s, t, r), u, &M, &J);
        local[k] = J;
      }
    }
    if (!have_m) M = path.StepTransform<double>(s, values, angles.q.data(), true);
    rotation[k] = M.topLeftCorner<3, 3>();
    u = rotation[k] * u + M.topRightCorner<3, 1>();
  }
  if (jacobians == nullptr && angle_jacobian == nullptr) return u;
  const std::vector<int>& sizes = path.block_sizes();
  for (size_t b = 0; jacobians && b < sizes.size(); ++b) {
    if (jacobians[b]) Eigen::Map<Eigen::MatrixXd>(jacobians[b], 3, sizes[b]).setZero();
  }
  const int num_angles = static_cast<int>(path.Variables().size());
  using AngleMap = Eigen::Map<Eigen::Matrix<double, 3, Eigen::Dynamic, Eigen::RowMajor>>;
  if (angle_jacobian) AngleMap(angle_jacobian, 3, num_angles).setZero();
  // Forwards: the rotation of the steps before k turns each local derivative
  // into the start frame.
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
  for (size_t k = 0; k < n; ++k) {
    const PathStep& s = steps[k];
    if (s.kind == PathStep::kLink) {
      const int b = path.LocalBlock(s.block);
      if (jacobians && jacobians[b]) {
        const int size = sizes[b];
        Eigen::Map<Eigen::Matrix<double, 3, Eigen::Dynamic, Eigen::RowMajor>>(jacobians[b], 3, size) +=
            R * local[k].leftCols(size);
      }
      // theta = q + offset (d = d + q, ...): the variable's derivative is its coordinate's.
      if (angle_jacobian && s.local_variable >= 0) {
        AngleMap(angle_jacobian, 3, num_angles).col(s.local_variable) += R * local[k].col(VariableColumn(s));
      }
    } else if (jacobians && s.kind == PathStep::kFrame) {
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
