// The floor of calib bench's Jacobian comparison: the end point of a DH path
// and its derivative with respect to every link's [a, d, alpha, offset],
// derived by hand. Backwards the end point u is carried through the links in
// double precision; each link's derivative is closed form given u:
//   forward  A = Rz(t) Tz(d) Tx(a) Rx(al), f = A u = Rz(t) (Rx(al) u + (a, 0, d)):
//     df/da = Rz(t) e_x, df/dd = e_z, df/dal = Rz(t) (e_x x Rx(al) u), df/dt = e_z x f
//   reversed A = Rx(-al) Tx(-a) Rz(-t) Tz(-d), g = Rz(-t) (u - d e_z), f = Rx(-al) (g - a e_x):
//     df/da = -e_x, df/dd = -Rx(-al) e_z, df/dal = -e_x x f, df/dt = -Rx(-al) (e_z x g)
// then turned into the start frame by the rotation of the links before.
// Frames are carried with their transforms but not differentiated. Tested
// against autodiff in tests/analytic_dh_test.cc; not used by the engine.
#pragma once

#include <cmath>
#include <vector>

#include <Eigen/Core>

#include "models/kinematic_path.h"

namespace calib::bench {

// jacobians[k]: 3 x 4 row-major for a link block, null otherwise.
inline Eigen::Vector3d AnalyticDhJacobians(const KinematicPath& path, const double* const* values,
                                           const double* q_local, double* const* jacobians) {
  const std::vector<PathStep>& steps = path.steps();
  const size_t n = steps.size();
  thread_local std::vector<Eigen::Matrix3d> rotation;
  thread_local std::vector<Eigen::Matrix<double, 3, 4>> local;
  rotation.resize(n);
  local.resize(n);
  Eigen::Vector3d u = Eigen::Vector3d::Zero();
  for (size_t k = n; k-- > 0;) {
    const PathStep& s = steps[k];
    if (s.kind != PathStep::kLink) {
      const Eigen::Matrix4d M = path.StepTransform<double>(s, values, q_local, true);
      rotation[k] = M.topLeftCorner<3, 3>();
      u = rotation[k] * u + M.topRightCorner<3, 1>();
      continue;
    }
    const double* p = values[path.LocalBlock(s.block)];
    const double t = q_local[s.local_variable] + p[kDhOffset];
    const double ct = std::cos(t), st = std::sin(t), ca = std::cos(p[kDhAlpha]), sa = std::sin(p[kDhAlpha]);
    Eigen::Matrix<double, 3, 4>& J = local[k];
    if (!s.reversed) {
      // Rx(al) u, then w = Rx(al) u + (a, 0, d), f = Rz(t) w.
      const Eigen::Vector3d rx(u[0], ca * u[1] - sa * u[2], sa * u[1] + ca * u[2]);
      const Eigen::Vector3d w(rx[0] + p[kDhA], rx[1], rx[2] + p[kDhD]);
      const Eigen::Vector3d f(ct * w[0] - st * w[1], st * w[0] + ct * w[1], w[2]);
      J.col(kDhA) << ct, st, 0;
      J.col(kDhD) << 0, 0, 1;
      // e_x x rx = (0, -rx_z, rx_y), turned by Rz(t).
      J.col(kDhAlpha) << st * rx[2], -ct * rx[2], rx[1];
      J.col(kDhOffset) << -f[1], f[0], 0;
      rotation[k] << ct, -st * ca, st * sa, st, ct * ca, -ct * sa, 0, sa, ca;
      u = f;
    } else {
      // g = Rz(-t) (u - d e_z), h = g - a e_x, f = Rx(-al) h.
      const Eigen::Vector3d v(u[0], u[1], u[2] - p[kDhD]);
      const Eigen::Vector3d g(ct * v[0] + st * v[1], -st * v[0] + ct * v[1], v[2]);
      const Eigen::Vector3d h(g[0] - p[kDhA], g[1], g[2]);
      const Eigen::Vector3d f(h[0], ca * h[1] + sa * h[2], -sa * h[1] + ca * h[2]);
      J.col(kDhA) << -1, 0, 0;
      J.col(kDhD) << 0, -sa, -ca;
      J.col(kDhAlpha) << 0, f[2], -f[1];
      // -Rx(-al) (e_z x g), e_z x g = (-g_y, g_x, 0).
      J.col(kDhOffset) << g[1], -ca * g[0], sa * g[0];
      rotation[k] << ct, st, 0, -ca * st, ca * ct, sa, sa * st, -sa * ct, ca;
      u = f;
    }
  }
  if (jacobians == nullptr) return u;
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
  for (size_t k = 0; k < n; ++k) {
    const PathStep& s = steps[k];
    if (s.kind == PathStep::kLink && jacobians[path.LocalBlock(s.block)]) {
      Eigen::Map<Eigen::Matrix<double, 3, 4, Eigen::RowMajor>> J(jacobians[path.LocalBlock(s.block)]);
      J = R * local[k];
    }
    R = R * rotation[k];
  }
  return u;
}

}  // namespace calib::bench
