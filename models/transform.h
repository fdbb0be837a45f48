// Homogeneous-transform primitives of the kinematics, templated on the scalar so
// the same code serves double (simulation, evaluation) and ceres::Jet (autodiff).
// Conventions: T_a_b maps points in frame b into frame a; angles in radians.
#pragma once

#include <ceres/jet.h>
#include <ceres/rotation.h>

#include <Eigen/Core>
#include <cmath>

namespace calib {

// sin and cos of one angle together: one libm call for a double, and for a
// jet one instead of the four that separate sin() and cos() of a jet make.
inline void SinCos(double x, double* s, double* c) {
  *s = std::sin(x);
  *c = std::cos(x);  // the compiler fuses the pair into one sincos
}
template <typename T, int N>
void SinCos(const ceres::Jet<T, N>& x, ceres::Jet<T, N>* s, ceres::Jet<T, N>* c) {
  T sa, ca;
  SinCos(x.a, &sa, &ca);
  *s = ceres::Jet<T, N>(sa, ca * x.v);
  *c = ceres::Jet<T, N>(ca, -sa * x.v);
}

template <typename T>
using Matrix4 = Eigen::Matrix<T, 4, 4>;
template <typename T>
using Vector3 = Eigen::Matrix<T, 3, 1>;

// sin and cos of one angle as a pair: `const auto [s, c] = SinCosOf(x);`.
template <typename T>
struct SinCosPair {
  T sin, cos;
};
template <typename T>
SinCosPair<T> SinCosOf(const T& x) {
  SinCosPair<T> r;
  SinCos(x, &r.sin, &r.cos);
  return r;
}

// The two DH link forms, from the sines and cosines of theta and alpha:
// standard (distal) DH, A = Rz(theta) Tz(d) Tx(a) Rx(alpha), the seed's dDH;
// Craig's modified DH, A = Rx(alpha) Tx(a) Rz(theta) Tz(d), a and alpha those
// of the link before the joint.
enum class DhForm { kStandard, kModified };
template <DhForm kForm, typename T>
Matrix4<T> DhMatrixTrig(const T& a, const T& d, const T& st, const T& ct, const T& sa, const T& ca) {
  Matrix4<T> m;
  if constexpr (kForm == DhForm::kStandard) {
    m << ct, -st * ca, st * sa, a * ct,  //
        st, ct * ca, -ct * sa, a * st,   //
        T(0), sa, ca, d,                 //
        T(0), T(0), T(0), T(1);
  } else {
    m << ct, -st, T(0), a,               //
        st * ca, ct * ca, -sa, -d * sa,  //
        st * sa, ct * sa, ca, d * ca,    //
        T(0), T(0), T(0), T(1);
  }
  return m;
}
template <DhForm kForm, typename T>
Matrix4<T> DhFormMatrix(const T& a, const T& d, const T& alpha, const T& theta) {
  const auto [st, ct] = SinCosOf(theta);
  const auto [sa, ca] = SinCosOf(alpha);
  return DhMatrixTrig<kForm, T>(a, d, st, ct, sa, ca);
}
template <typename T>
Matrix4<T> DhMatrix(const T& a, const T& d, const T& alpha, const T& theta) {
  return DhFormMatrix<DhForm::kStandard, T>(a, d, alpha, theta);
}
template <typename T>
Matrix4<T> ModifiedDhMatrix(const T& a, const T& d, const T& alpha, const T& theta) {
  return DhFormMatrix<DhForm::kModified, T>(a, d, alpha, theta);
}

// The seed's rDH matrix (Roncone et al. 2014, after eq. 1): the inverse of a
// standard link written in the reversed parameters (a^, d^, alpha^, theta^) =
// -(a, d, alpha, theta). It is Craig's modified DH link in those parameters,
// Tx(a^) Rx(alpha^) Rz(theta^) Tz(d^).
template <typename T>
Matrix4<T> ReversedDhMatrix(const T& a_hat, const T& d_hat, const T& alpha_hat, const T& theta_hat) {
  return ModifiedDhMatrix<T>(a_hat, d_hat, alpha_hat, theta_hat);
}

// Hayati's link: the standard DH link followed by Ry(beta),
// A = Rz(theta) Tz(d) Tx(a) Rx(alpha) Ry(beta).
template <typename T>
Matrix4<T> HayatiMatrix(const T& a, const T& d, const T& alpha, const T& theta, const T& beta) {
  T cb, sb;
  SinCos(beta, &sb, &cb);
  Matrix4<T> ry = Matrix4<T>::Identity();
  ry(0, 0) = cb;
  ry(0, 2) = sb;
  ry(2, 0) = -sb;
  ry(2, 2) = cb;
  return DhMatrix<T>(a, d, alpha, theta) * ry;
}

// Rotation by `angle` about the unit axis `u` (Rodrigues), as a transform.
template <typename T>
Matrix4<T> AxisRotation(const Eigen::Vector3d& u, const T& angle) {
  T s, c;
  SinCos(angle, &s, &c);
  const T v = T(1) - c;
  Matrix4<T> m = Matrix4<T>::Identity();
  m(0, 0) = c + u[0] * u[0] * v;
  m(0, 1) = u[0] * u[1] * v - u[2] * s;
  m(0, 2) = u[0] * u[2] * v + u[1] * s;
  m(1, 0) = u[1] * u[0] * v + u[2] * s;
  m(1, 1) = c + u[1] * u[1] * v;
  m(1, 2) = u[1] * u[2] * v - u[0] * s;
  m(2, 0) = u[2] * u[0] * v - u[1] * s;
  m(2, 1) = u[2] * u[1] * v + u[0] * s;
  m(2, 2) = c + u[2] * u[2] * v;
  return m;
}

// Fixed transform from a translation and roll-pitch-yaw angles:
// R = Rz(yaw) Ry(pitch) Rx(roll) (URDF convention).
template <typename T>
Matrix4<T> XyzRpyMatrix(const T* xyz, const T* rpy) {
  using std::cos;
  using std::sin;
  const T cr = cos(rpy[0]), sr = sin(rpy[0]);
  const T cp = cos(rpy[1]), sp = sin(rpy[1]);
  const T cy = cos(rpy[2]), sy = sin(rpy[2]);
  Matrix4<T> m;
  m << cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr, xyz[0],  //
      sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr, xyz[1],   //
      -sp, cp * sr, cp * cr, xyz[2],                                     //
      T(0), T(0), T(0), T(1);
  return m;
}

// Exp of a rotation vector r: a rotation by |r| about r/|r| (Rodrigues; at
// |r|^2 below machine epsilon its first order, I + [r]x, which carries the
// exact derivative at r = 0).
template <typename T>
Eigen::Matrix<T, 3, 3> RotationVectorMatrix(const T* r) {
  Eigen::Matrix<T, 3, 3> R;
  ceres::AngleAxisToRotationMatrix(r, ceres::ColumnMajorAdapter3x3(R.data()));
  return R;
}

// A URDF origin in the engine's chart: T(xyz) R0 Exp(r), R0 fixed (the
// robot file's rotation), r the rotation vector the calibration moves.
template <typename T>
Matrix4<T> OriginChartMatrix(const T* xyz, const Eigen::Matrix3d& R0, const T* r) {
  Matrix4<T> m = Matrix4<T>::Identity();
  m.template topLeftCorner<3, 3>() = R0.template cast<T>() * RotationVectorMatrix<T>(r);
  m.template topRightCorner<3, 1>() << xyz[0], xyz[1], xyz[2];
  return m;
}

// Roll, pitch and yaw of a rotation, the inverse of XyzRpyMatrix's rotation
// (URDF: R = Rz(yaw) Ry(pitch) Rx(roll)); exactly at gimbal lock yaw is taken as 0.
inline Eigen::Matrix<double, 3, 1> RollPitchYaw(const Eigen::Matrix<double, 3, 3>& R) {
  // Yaw from the first column, then roll from the rotation with that yaw
  // taken out (Rz(-yaw) R = Ry(pitch) Rx(roll)): exact to rounding for every
  // pitch, at and near +-90 degrees too, where roll and yaw from the small
  // entries alone would lose digits.
  const double c = std::hypot(R(0, 0), R(1, 0));
  const double yaw = c > 0 ? std::atan2(R(1, 0), R(0, 0)) : 0.0;
  const double pitch = std::atan2(-R(2, 0), c);
  const double cy = std::cos(yaw), sy = std::sin(yaw);
  const double roll = std::atan2(sy * R(0, 2) - cy * R(1, 2), cy * R(1, 1) - sy * R(0, 1));
  return Eigen::Matrix<double, 3, 1>(roll, pitch, yaw);
}

// Inverse of a rigid transform without a general matrix inverse.
template <typename T>
Matrix4<T> RigidInverse(const Matrix4<T>& m) {
  Matrix4<T> inv = Matrix4<T>::Identity();
  inv.template topLeftCorner<3, 3>() = m.template topLeftCorner<3, 3>().transpose();
  inv.template topRightCorner<3, 1>() =
      -(m.template topLeftCorner<3, 3>().transpose() * m.template topRightCorner<3, 1>());
  return inv;
}

}  // namespace calib
