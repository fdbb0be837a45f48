// The camera models against OpenCV 4.6 (cv2.projectPoints and
// cv2.fisheye.projectPoints; the values are printed by
// scripts/opencv_projection_reference.py), their derivatives through jets
// against central differences, the fisheye's limit on its axis, and the
// points that do not project.
#include <ceres/jet.h>
#include <gtest/gtest.h>

#include <Eigen/Core>
#include <cmath>
#include <vector>

#include "models/base/errors.h"
#include "models/camera_model.h"

namespace calib {
namespace {

struct Reference {
  Eigen::Vector3d X;
  Eigen::Vector2d uv;  // OpenCV's
};

CameraIntrinsics Camera(CameraProjection projection, std::vector<double> distortion) {
  CameraIntrinsics c;
  c.projection = projection;
  c.fx = 812.5;
  c.fy = 798.25;
  c.cx = 641.3;
  c.cy = 477.9;
  c.distortion = std::move(distortion);
  return c;
}

void ExpectOpenCv(const CameraIntrinsics& camera, const std::vector<Reference>& cases) {
  for (const Reference& r : cases) {
    Eigen::Vector2d uv;
    ASSERT_TRUE(ProjectPoint(camera, r.X, &uv)) << r.X.transpose();
    EXPECT_NEAR(uv[0], r.uv[0], 1e-9) << r.X.transpose();
    EXPECT_NEAR(uv[1], r.uv[1], 1e-9) << r.X.transpose();
  }
}

TEST(CameraModel, FiveCoefficientPinholeIsOpenCvs) {
  ExpectOpenCv(Camera(CameraProjection::kPinhole, {-0.28, 0.11, 0.0012, -0.0009, -0.021}),
               {{{0.12, -0.07, 0.85}, {755.08553388228495, 412.70361213327976}},
                {{-0.31, 0.22, 0.64}, {280.66962335421863, 729.50065943088032}},
                {{0.0, 0.0, 1.3}, {641.3, 477.9}},
                {{0.45, 0.38, 0.52}, {1187.1709820277306, 932.78043801774663}}});
}

TEST(CameraModel, RationalPinholeIsOpenCvs) {
  ExpectOpenCv(Camera(CameraProjection::kPinhole, {0.31, -0.12, 0.0015, -0.0011, 0.042, 0.62, -0.09, 0.11}),
               {{{0.12, -0.07, 0.85}, {754.9810229791774, 412.76741690720917}},
                {{-0.31, 0.22, 0.64}, {284.28736756396495, 727.02276927329297}},
                {{0.0, 0.0, 1.3}, {641.3, 477.9}},
                {{0.45, 0.38, 0.52}, {1122.518512355105, 879.62272150558408}}});
}

TEST(CameraModel, FisheyeIsOpenCvs) {
  ExpectOpenCv(Camera(CameraProjection::kFisheye, {-0.013, 0.0042, -0.0021, 0.0005}),
               {{{0.12, -0.07, 0.85}, {754.96210405858142, 412.75995672273444}},
                {{-0.31, 0.22, 0.64}, {287.39058282705906, 724.65653517350279}},
                {{0.0, 0.0, 1.3}, {641.3, 477.9}},
                {{0.45, 0.38, 0.52}, {1163.3072781467945, 910.97508435325244}}});
}

// d(u, v) / d(fx fy cx cy, distortion, X) through jets, against central
// differences of the double projection.
void ExpectJetsMatchDifferences(const CameraIntrinsics& camera, const Eigen::Vector3d& X) {
  constexpr int kN = 4 + 8 + 3;
  using Jet = ceres::Jet<double, kN>;
  const int nd = DistortionSize(camera.projection);
  std::vector<double> x = camera.Focal();
  const std::vector<double> d = camera.Distortion();
  x.insert(x.end(), d.begin(), d.end());
  x.insert(x.end(), X.data(), X.data() + 3);
  const int n = static_cast<int>(x.size());
  std::vector<Jet> j(n);
  for (int i = 0; i < n; ++i) j[i] = Jet(x[i], i);
  Jet uv[2];
  ASSERT_TRUE(ProjectPoint(camera.projection, j.data(), j.data() + 4, j.data() + 4 + nd, uv));
  auto f = [&](const std::vector<double>& v) {
    Eigen::Vector2d out;
    EXPECT_TRUE(ProjectPoint(camera.projection, v.data(), v.data() + 4, v.data() + 4 + nd, out.data()));
    return out;
  };
  for (int i = 0; i < n; ++i) {
    const double h = 1e-6 * std::max(1.0, std::abs(x[i]));
    std::vector<double> up = x, down = x;
    up[i] += h;
    down[i] -= h;
    const Eigen::Vector2d numeric = (f(up) - f(down)) / (2 * h);
    for (int r = 0; r < 2; ++r) {
      EXPECT_NEAR(uv[r].v[i], numeric[r], 1e-5 * std::max(1.0, std::abs(numeric[r]))) << "value " << i;
    }
  }
}

TEST(CameraModel, JetDerivativesMatchCentralDifferences) {
  for (const Eigen::Vector3d& X : {Eigen::Vector3d(0.12, -0.07, 0.85), Eigen::Vector3d(-0.31, 0.22, 0.64)}) {
    ExpectJetsMatchDifferences(
        Camera(CameraProjection::kPinhole, {0.31, -0.12, 0.0015, -0.0011, 0.042, 0.62, -0.09, 0.11}), X);
    ExpectJetsMatchDifferences(Camera(CameraProjection::kFisheye, {-0.013, 0.0042, -0.0021, 0.0005}), X);
  }
}

TEST(CameraModel, FisheyeIsContinuousWithFiniteDerivativesOnItsAxis) {
  const CameraIntrinsics camera = Camera(CameraProjection::kFisheye, {-0.013, 0.0042, -0.0021, 0.0005});
  // Just inside and just outside the near-axis branch (r^2 = 1e-16).
  Eigen::Vector2d inside, outside;
  ASSERT_TRUE(ProjectPoint(camera, Eigen::Vector3d(0.99e-8, 0, 1), &inside));
  ASSERT_TRUE(ProjectPoint(camera, Eigen::Vector3d(1.01e-8, 0, 1), &outside));
  EXPECT_NEAR((outside - inside).norm(), 812.5 * 0.02e-8, 1e-9);
  // On the axis itself the derivative with respect to X is the pinhole's, fx / Z.
  using Jet = ceres::Jet<double, 3>;
  const std::vector<double> k = camera.Focal(), d = camera.Distortion();
  std::vector<Jet> kj(k.begin(), k.end()), dj(d.begin(), d.end());
  const Jet X[3] = {Jet(0.0, 0), Jet(0.0, 1), Jet(2.0, 2)};
  Jet uv[2];
  ASSERT_TRUE(ProjectPoint(camera.projection, kj.data(), dj.data(), X, uv));
  EXPECT_TRUE(uv[0].v.allFinite() && uv[1].v.allFinite());
  EXPECT_NEAR(uv[0].v[0], 812.5 / 2.0, 1e-12);
  EXPECT_NEAR(uv[1].v[1], 798.25 / 2.0, 1e-12);
}

TEST(CameraModel, PointsBehindOrBesideTheCameraDoNotProject) {
  for (CameraProjection projection : {CameraProjection::kPinhole, CameraProjection::kFisheye}) {
    const CameraIntrinsics camera = Camera(projection, {});
    Eigen::Vector2d uv(-1, -1);
    EXPECT_FALSE(ProjectPoint(camera, Eigen::Vector3d(0.1, 0.0, -0.5), &uv));
    EXPECT_FALSE(ProjectPoint(camera, Eigen::Vector3d(0.1, 0.0, 0.0), &uv));
    EXPECT_FALSE(ProjectPoint(camera, Eigen::Vector3d(1.0, 0.0, 0.04), &uv));  // 87.7 degrees off the axis
    EXPECT_EQ(uv, Eigen::Vector2d(-1, -1)) << "left alone";
    EXPECT_TRUE(ProjectPoint(camera, Eigen::Vector3d(1.0, 0.0, 0.06), &uv));  // 86.6 degrees
  }
}

TEST(CameraModel, BadIntrinsicsAreRefusedWithTheirName) {
  auto message = [](const CameraIntrinsics& c) {
    try {
      CheckIntrinsics(c, "camera 'left'");
    } catch (const InputError& e) {
      return std::string(e.what());
    }
    return std::string();
  };
  CameraIntrinsics c = Camera(CameraProjection::kPinhole, {});
  EXPECT_EQ(message(c), "");
  c.distortion = {0.1, 0.2, 0.0, 0.0, 0.01};  // OpenCV's plain five
  EXPECT_EQ(message(c), "");
  c.distortion = {0.1, 0.2, 0.0};
  EXPECT_NE(message(c).find("camera 'left': a pinhole camera has 8 (or OpenCV's plain 5) distortion coefficients, got 3"),
            std::string::npos)
      << message(c);
  c = Camera(CameraProjection::kFisheye, {0.1, 0.2, 0.0, 0.0, 0.01});
  EXPECT_NE(message(c).find("a fisheye camera has 4 distortion coefficients, got 5"), std::string::npos);
  c = Camera(CameraProjection::kPinhole, {});
  c.fx = 0;
  EXPECT_NE(message(c).find("fx, fy must be finite and above 0"), std::string::npos);
  c = Camera(CameraProjection::kPinhole, {});
  c.cx = 2000;
  EXPECT_NE(message(c).find("principal point (cx, cy) must lie in the 1280 x 960 px image"), std::string::npos);
  c = Camera(CameraProjection::kPinhole, {std::nan(""), 0, 0, 0, 0});
  EXPECT_NE(message(c).find("not a finite number"), std::string::npos);
}

}  // namespace
}  // namespace calib
