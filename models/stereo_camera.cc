#include "models/stereo_camera.h"

namespace calib {

Eigen::Vector3d StereoCamera::Project(const Eigen::Vector3d& p) const {
  return Eigen::Vector3d(focal_px * p.x() / p.z(), focal_px * p.y() / p.z(), focal_px * (p.x() - baseline_m) / p.z());
}

Eigen::Vector3d StereoCamera::Triangulate(const Eigen::Vector3d& px) const {
  const double disparity = px[0] - px[2];  // f b / z
  const double z = focal_px * baseline_m / disparity;
  return Eigen::Vector3d(px[0] * z / focal_px, px[1] * z / focal_px, z);
}

Eigen::Matrix3d StereoCamera::Covariance(const Eigen::Vector3d& p) const {
  // J = d Triangulate / d pixels at Project(p).
  const Eigen::Vector3d px = Project(p);
  const double d = px[0] - px[2];
  const double fb = focal_px * baseline_m;
  const double z = fb / d;
  Eigen::Matrix3d J;
  // z = fb/d: dz/du_l = -fb/d^2, dz/du_r = +fb/d^2; x = u_l z / f; y = v z / f.
  const double dz_dul = -fb / (d * d), dz_dur = fb / (d * d);
  J << z / focal_px + px[0] / focal_px * dz_dul, 0, px[0] / focal_px * dz_dur,  //
      px[1] / focal_px * dz_dul, z / focal_px, px[1] / focal_px * dz_dur,       //
      dz_dul, 0, dz_dur;
  return pixel_sigma * pixel_sigma * J * J.transpose();
}

Eigen::Vector3d StereoCamera::Sense(const Eigen::Vector3d& p, std::mt19937_64* rng) const {
  std::normal_distribution<double> noise(0.0, pixel_sigma);
  Eigen::Vector3d px = Project(p);
  for (int i = 0; i < 3; ++i) px[i] += noise(*rng);
  return Triangulate(px);
}

}  // namespace calib
