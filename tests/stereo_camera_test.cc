// The stereo sensor: triangulation inverts projection, and the predicted
// covariance (depth noise growing as z^2) matches Monte Carlo.
#include "models/stereo_camera.h"

#include <gtest/gtest.h>

namespace calib {
namespace {

TEST(StereoCamera, TriangulationInvertsProjection) {
  const StereoCamera cam;
  for (const Eigen::Vector3d& p : {Eigen::Vector3d(0.1, -0.2, 0.8), Eigen::Vector3d(-0.3, 0.05, 1.7)}) {
    EXPECT_LT((cam.Triangulate(cam.Project(p)) - p).norm(), 1e-12);
  }
}

TEST(StereoCamera, CovarianceMatchesMonteCarloAndGrowsWithDepthSquared) {
  const StereoCamera cam;
  std::mt19937_64 rng(3);
  for (double z : {0.8, 1.6}) {
    const Eigen::Vector3d p(0.1, 0.05, z);
    Eigen::Matrix3d sample = Eigen::Matrix3d::Zero();
    const int K = 20000;
    for (int k = 0; k < K; ++k) {
      const Eigen::Vector3d e = cam.Sense(p, &rng) - p;
      sample += e * e.transpose() / K;
    }
    const Eigen::Matrix3d predicted = cam.Covariance(p);
    EXPECT_NEAR(std::sqrt(sample(2, 2)), std::sqrt(predicted(2, 2)), 0.03 * std::sqrt(predicted(2, 2)));
    EXPECT_NEAR(std::sqrt(sample(0, 0)), std::sqrt(predicted(0, 0)), 0.03 * std::sqrt(predicted(0, 0)));
  }
  // sigma_z = z^2 sqrt(2) sigma_px / (f b): doubling the depth quadruples it.
  const double s1 = std::sqrt(cam.Covariance({0, 0, 0.8})(2, 2)), s2 = std::sqrt(cam.Covariance({0, 0, 1.6})(2, 2));
  EXPECT_NEAR(s2 / s1, 4.0, 1e-9);
  EXPECT_NEAR(s1, 0.64 * std::sqrt(2.0) * 0.2 / 120.0, 1e-12);
}

}  // namespace
}  // namespace calib
