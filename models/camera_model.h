// A camera as OpenCV models it: a point X = (X, Y, Z) in the camera's optical
// frame (z forward, x right, y down) projects to pixels (u, v) through
//
//   pinhole (cv::projectPoints, the rational model with tangential terms):
//     x = X / Z, y = Y / Z, r2 = x^2 + y^2,
//     s = (1 + k1 r2 + k2 r2^2 + k3 r2^3) / (1 + k4 r2 + k5 r2^2 + k6 r2^3),
//     x'' = x s + 2 p1 x y + p2 (r2 + 2 x^2),  y'' = y s + p1 (r2 + 2 y^2) + 2 p2 x y;
//   fisheye (cv::fisheye::projectPoints, equidistant, no skew):
//     r = sqrt(x^2 + y^2), t = atan(r), t_d = t (1 + k1 t^2 + k2 t^4 + k3 t^6 + k4 t^8),
//     x'' = (t_d / r) x,  y'' = (t_d / r) y;
//   u = fx x'' + cx,  v = fy y'' + cy.
//
// OpenCV's plain five coefficients (k1 k2 p1 p2 k3) are the pinhole model with
// k4 = k5 = k6 = 0. The intrinsics are two parameter blocks of a camera:
// (fx, fy, cx, cy) [px] and the distortion coefficients, in OpenCV's order
// (pinhole: k1 k2 p1 p2 k3 k4 k5 k6; fisheye: k1 k2 k3 k4) [unitless].
#pragma once

#include <Eigen/Core>
#include <cmath>
#include <string>
#include <vector>

#include "models/base/name_table.h"

namespace calib {

enum class CameraProjection { kPinhole, kFisheye };
// pinhole | fisheye
const NameTable<CameraProjection>& CameraProjectionNames();

// Distortion coefficients each projection reads, OpenCV's names and order.
int DistortionSize(CameraProjection projection);
std::vector<std::string> DistortionNames(CameraProjection projection);

// A point closer to the camera's plane than this (Z / |X|, the cosine of its
// angle off the optical axis) does not project: behind the camera, or at
// more than about 87 degrees off its axis, where no lens of these models sees.
constexpr double kMinViewCosine = 0.05;

struct CameraIntrinsics {
  CameraProjection projection = CameraProjection::kPinhole;
  double fx = 1000, fy = 1000, cx = 640, cy = 480;  // [px]
  std::vector<double> distortion;                   // DistortionSize(projection) values; empty: all 0
  int width = 1280, height = 960;                   // image size [px]

  // The (fx, fy, cx, cy) block and the distortion block (zeros filled in).
  std::vector<double> Focal() const { return {fx, fy, cx, cy}; }
  std::vector<double> Distortion() const;
};

// Whether the point projects (its Z / |X| above kMinViewCosine); uv written
// when it does. k: fx fy cx cy; d: DistortionSize(projection) coefficients.
template <typename T>
bool ProjectPoint(CameraProjection projection, const T* k, const T* d, const T* X, T* uv) {
  using std::atan;
  using std::sqrt;
  const T norm2 = X[0] * X[0] + X[1] * X[1] + X[2] * X[2];
  if (!(X[2] > T(0)) || !(X[2] * X[2] > T(kMinViewCosine * kMinViewCosine) * norm2)) return false;
  const T x = X[0] / X[2], y = X[1] / X[2];
  const T r2 = x * x + y * y;
  T xd, yd;
  if (projection == CameraProjection::kPinhole) {
    const T radial = (T(1) + r2 * (d[0] + r2 * (d[1] + r2 * d[4]))) / (T(1) + r2 * (d[5] + r2 * (d[6] + r2 * d[7])));
    xd = x * radial + T(2) * d[2] * x * y + d[3] * (r2 + T(2) * x * x);
    yd = y * radial + d[2] * (r2 + T(2) * y * y) + T(2) * d[3] * x * y;
  } else {
    // t_d / r, with its limit 1 + (k1 - 1/3) r^2 near the axis, where r's
    // derivative is undefined.
    T scale;
    if (r2 < T(1e-16)) {
      scale = T(1) + (d[0] - T(1.0 / 3.0)) * r2;
    } else {
      const T r = sqrt(r2);
      const T t = atan(r), t2 = t * t;
      scale = t * (T(1) + t2 * (d[0] + t2 * (d[1] + t2 * (d[2] + t2 * d[3])))) / r;
    }
    xd = x * scale;
    yd = y * scale;
  }
  uv[0] = k[0] * xd + k[2];
  uv[1] = k[1] * yd + k[3];
  return true;
}

// The same with the intrinsics of `camera`, in double precision.
bool ProjectPoint(const CameraIntrinsics& camera, const Eigen::Vector3d& X, Eigen::Vector2d* uv);

// Throws InputError (naming `where`) for a focal length not above 0, a
// principal point outside the image, a distortion of the wrong size or a
// non-finite value.
void CheckIntrinsics(const CameraIntrinsics& camera, const std::string& where);

}  // namespace calib
