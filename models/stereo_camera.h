// A rectified stereo pair as a 3-D point sensor: a point in the left camera's
// optical frame (z forward, x right, y down) projects to pixels (u_l, v, u_r);
// pixel noise on them triangulates into noise that grows with depth as
// z^2 / (f b), the stereo behaviour seed 002's cube localisation has.
#pragma once

#include <Eigen/Core>
#include <random>

namespace calib {

struct StereoCamera {
  double focal_px = 1000.0;  // focal length [px]
  double baseline_m = 0.12;  // Bumblebee2-like baseline [m]
  double pixel_sigma = 0.2;  // std of each localised pixel coordinate [px]

  // (u_l, v, u_r) in pixels relative to the principal point.
  Eigen::Vector3d Project(const Eigen::Vector3d& p) const;
  Eigen::Vector3d Triangulate(const Eigen::Vector3d& pixels) const;
  // First-order covariance of the triangulated point [m^2].
  Eigen::Matrix3d Covariance(const Eigen::Vector3d& p) const;
  // The point as the sensor reports it: projected, pixel noise, triangulated.
  Eigen::Vector3d Sense(const Eigen::Vector3d& p, std::mt19937_64* rng) const;
};

}  // namespace calib
