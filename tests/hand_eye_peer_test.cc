// The engine's reprojection refinement against OpenCV's five AX = XB hand-eye
// methods (cv::calibrateHandEye: Tsai, Park, Horaud, Andreff, Daniilidis) on
// the same detections: the eye-in-hand scene of tests/eye_in_hand_scene.h,
// 25 views, 0.3 px pixel noise, the robot's poses exact. OpenCV gets each
// view's board pose from cv::solvePnP with the true intrinsics and the
// robot's flange poses; the engine fits the pixels themselves, with the
// camera's mount and the board's pose free, from a mount 1.3 cm and 1.1 degrees
// off. Over 10 draws, the median errors of the mount against the truth: the
// engine's below every one of OpenCV's methods', in rotation and in
// translation (the test prints the medians and the ratios).
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <opencv2/calib3d.hpp>
#include <opencv2/core/eigen.hpp>
#include <string>
#include <vector>

#include "calib/analysis/analysis.h"
#include "tests/eye_in_hand_scene.h"

namespace calib {
namespace {

struct MountError {
  double rotation_deg = 0, translation_mm = 0;
};

MountError ErrorOf(const Eigen::Matrix4d& estimate, const Eigen::Matrix4d& truth) {
  MountError e;
  const Eigen::Matrix3d dR = estimate.topLeftCorner<3, 3>().transpose() * truth.topLeftCorner<3, 3>();
  e.rotation_deg = Eigen::AngleAxisd(dR).angle() * 180 / M_PI;
  e.translation_mm = (estimate.topRightCorner<3, 1>() - truth.topRightCorner<3, 1>()).norm() * 1e3;
  return e;
}

// OpenCV's copies between its matrices and Eigen's (opencv2/core/eigen.hpp).
cv::Mat ToCv(const Eigen::MatrixXd& m) {
  cv::Mat out;
  cv::eigen2cv(m, out);
  return out;
}

// The camera's pose on the flange that `values` hold.
Eigen::Matrix4d MountOf(const CalibrationProblem& problem, const ParameterValues& values) {
  const int t = problem.layout.Find("camera.translation"), r = problem.layout.Find("camera.rotation");
  Frame f;
  std::copy(values[t].begin(), values[t].end(), f.translation.begin());
  std::copy(values[r].begin(), values[r].end(), f.rotation.begin());
  return f.T_parent_frame();
}

const std::map<std::string, cv::HandEyeCalibrationMethod>& Methods() {
  static const std::map<std::string, cv::HandEyeCalibrationMethod> methods = {
      {"Tsai", cv::CALIB_HAND_EYE_TSAI},
      {"Park", cv::CALIB_HAND_EYE_PARK},
      {"Horaud", cv::CALIB_HAND_EYE_HORAUD},
      {"Andreff", cv::CALIB_HAND_EYE_ANDREFF},
      {"Daniilidis", cv::CALIB_HAND_EYE_DANIILIDIS}};
  return methods;
}

// OpenCV's estimate of the mount by `method` from the same pixels: each
// view's board pose by PnP, then AX = XB with the flange poses.
Eigen::Matrix4d OpenCvMount(const RobotModel& truth,
                            const std::vector<std::vector<double>>& views,
                            const std::vector<PixelSample>& pixels,
                            cv::HandEyeCalibrationMethod method) {
  const CameraIntrinsics camera = test::Intrinsics();
  Eigen::Matrix3d K;
  K << camera.fx, 0, camera.cx, 0, camera.fy, camera.cy, 0, 0, 1;
  const cv::Mat k = ToCv(K), d = ToCv(Eigen::Map<const Eigen::RowVectorXd>(camera.distortion.data(), 5));
  const auto flange = FramePath(truth, "root", "flange");
  std::vector<cv::Mat> R_gripper2base, t_gripper2base, R_target2cam, t_target2cam;
  for (const std::vector<double>& q : views) {
    std::vector<cv::Point3d> object;
    std::vector<cv::Point2d> image;
    for (const PixelSample& s : pixels) {
      if (s.q != q) continue;
      object.emplace_back(s.point.x(), s.point.y(), s.point.z());
      image.emplace_back(s.pixel.x(), s.pixel.y());
    }
    cv::Mat rvec, tvec, R;
    EXPECT_TRUE(cv::solvePnP(object, image, k, d, rvec, tvec, false, cv::SOLVEPNP_ITERATIVE));
    cv::Rodrigues(rvec, R);
    R_target2cam.push_back(R);
    t_target2cam.push_back(tvec);
    const Eigen::Matrix4d T = flange->Evaluate(truth, q.data());
    R_gripper2base.push_back(ToCv(T.topLeftCorner<3, 3>()));
    t_gripper2base.push_back(ToCv(T.topRightCorner<3, 1>()));
  }
  cv::Mat R, t;
  cv::calibrateHandEye(R_gripper2base, t_gripper2base, R_target2cam, t_target2cam, R, t, method);
  Eigen::Matrix4d X = Eigen::Matrix4d::Identity();
  Eigen::Matrix3d rotation;
  Eigen::Vector3d translation;
  cv::cv2eigen(R, rotation);
  cv::cv2eigen(t, translation);
  X.topLeftCorner<3, 3>() = rotation;
  X.topRightCorner<3, 1>() = translation;
  return X;
}

double Median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.size() % 2 ? v[v.size() / 2] : 0.5 * (v[v.size() / 2 - 1] + v[v.size() / 2]);
}

TEST(HandEyePeer, ReprojectionBeatsEveryAxXbMethodOnTheSameDetections) {
  const RobotModel truth = test::EyeInHandUr5(0.01);
  const Eigen::Matrix4d true_mount = truth.frames[truth.FrameIndex("camera")].T_parent_frame();
  std::map<std::string, std::vector<double>> rotation, translation;
  for (uint64_t seed = 1; seed <= 10; ++seed) {
    const std::vector<std::vector<double>> views = test::Views(truth, 25, 100 + seed);
    const std::vector<PixelSample> pixels = test::Observe(truth, views, 0.3, 200 + seed);
    for (const auto& [name, method] : Methods()) {
      const MountError e = ErrorOf(OpenCvMount(truth, views, pixels, method), true_mount);
      rotation[name].push_back(e.rotation_deg);
      translation[name].push_back(e.translation_mm);
    }
    const CalibrationProblem problem = test::HandEyeProblem(pixels);
    const AnalyzedRun run = RunAndAnalyze(problem, SilentReporter(), false);
    ASSERT_GE(run.run.best, 0);
    const MountError e = ErrorOf(MountOf(problem, run.run.trials[run.run.best].final), true_mount);
    rotation["engine"].push_back(e.rotation_deg);
    translation["engine"].push_back(e.translation_mm);
  }
  // The maximum-likelihood fit of the pixels is at least as good as each
  // algebraic method that only sees the per-view poses, in both.
  double best_rotation = INFINITY, best_translation = INFINITY;
  std::printf("median mount error over 10 draws (25 views, 0.3 px, exact robot poses):\n");
  for (const auto& [name, r] : rotation) {
    std::printf("  %-10s %.4f deg  %.4f mm\n", name.c_str(), Median(r), Median(translation[name]));
    if (name == "engine") continue;
    EXPECT_LT(Median(rotation["engine"]), Median(r)) << name;
    EXPECT_LT(Median(translation["engine"]), Median(translation[name])) << name;
    best_rotation = std::min(best_rotation, Median(r));
    best_translation = std::min(best_translation, Median(translation[name]));
  }
  std::printf("  the engine against the best AX = XB method: %.1fx in rotation, %.1fx in translation\n",
              best_rotation / Median(rotation["engine"]),
              best_translation / Median(translation["engine"]));
}

}  // namespace
}  // namespace calib
