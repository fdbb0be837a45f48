// An eye-in-hand scene for the camera tests: a UR5 with a camera on its
// flange sees a 9 x 6 board of 3 cm squares lying on the table, from views
// found by IK; pixels projected through the true model, with noise or exact;
// and the calibration problem on the nominal model with the camera's mount
// and the board's pose free.
#pragma once

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "calib/engine/calibration_problem.h"
#include "calib/engine/parameters.h"
#include "datasets/dataset.h"
#include "datasets/io/robot_io.h"
#include "datasets/simulators/inverse_kinematics.h"
#include "problems/camera/pixel_kind.h"
#include "tests/test_util.h"

namespace calib::test {

constexpr int kColumns = 9, kRows = 6;
constexpr double kSquareM = 0.03;

inline CameraIntrinsics Intrinsics() {
  CameraIntrinsics c;
  c.fx = 900;
  c.fy = 905;
  c.cx = 642;
  c.cy = 481;
  c.distortion = {-0.21, 0.08, 0.0007, -0.0004, -0.01};
  return c;
}

// The UR5 with a camera on its flange and a board on the table; `offset`
// moves both away from their nominal poses (the truth of a simulation).
inline RobotModel EyeInHandUr5(double offset) {
  RobotModel m = LoadRobotModel(Source("models/robots/ur5_probe.json"));
  Frame camera;
  camera.name = "camera";
  camera.parent_joint = 5;
  camera.SetTransform((Eigen::Translation3d(0.0 + offset, 0.06 - 0.5 * offset, 0.04 + 0.7 * offset) *
                       Eigen::AngleAxisd(0.1 + 2 * offset, Eigen::Vector3d(0.2, 0.1, 1.0).normalized()))
                          .matrix());
  Frame board;
  board.name = "board";
  board.parent_joint = -1;
  board.SetTransform((Eigen::Translation3d(-0.52 - offset, -0.18 + 0.8 * offset, 0.0 + 0.3 * offset) *
                      Eigen::AngleAxisd(-1.5 * offset, Eigen::Vector3d(0.3, -0.2, 1.0).normalized()))
                         .matrix());
  Frame flange;  // the frame after the last joint: the robot's pose, as a controller reports it
  flange.name = "flange";
  flange.parent_joint = 5;
  m.frames.push_back(camera);
  m.frames.push_back(board);
  m.frames.push_back(flange);
  std::string error;
  if (!m.Finalize(&error)) ADD_FAILURE() << error;
  return m;
}

inline std::vector<Eigen::Vector3d> Corners() {
  std::vector<Eigen::Vector3d> out;
  for (int r = 0; r < kRows; ++r) {
    for (int c = 0; c < kColumns; ++c) out.emplace_back(c * kSquareM, r * kSquareM, 0.0);
  }
  return out;
}

// `n` configurations that put the camera above the board looking at its
// centre, found by IK on `model`: from a distance of 0.30-0.45 m, in
// directions up to 35 degrees off the board's normal (uniform over that cap),
// rolled about the optical axis by up to 90 degrees either way; the spread a
// hand-eye capture is usually told to have.
inline std::vector<std::vector<double>> Views(const RobotModel& model, int n, uint64_t seed) {
  IkSetup setup{*FramePath(model, "root", "camera"), {0, 1, 2, 3, 4, 5}, {0, -M_PI / 2, M_PI / 2, -M_PI / 2, -M_PI / 2, 0}};
  const Eigen::Vector3d centre(-0.40, -0.105, 0.0);
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> unit(0.0, 1.0), distance(0.30, 0.45), roll(-M_PI / 2, M_PI / 2);
  const double cos_max = std::cos(35 * M_PI / 180);
  std::vector<std::vector<double>> out;
  for (int attempt = 0; attempt < 40 * n && static_cast<int>(out.size()) < n; ++attempt) {
    const double c = 1 - unit(rng) * (1 - cos_max), s = std::sqrt(1 - c * c), phi = 2 * M_PI * unit(rng);
    const Eigen::Vector3d direction(s * std::cos(phi), s * std::sin(phi), c);
    const Eigen::Vector3d at = centre + distance(rng) * direction;
    const Eigen::Vector3d z = -direction;
    const Eigen::Vector3d x0 = z.cross(Eigen::Vector3d::UnitY()).normalized();
    const Eigen::Vector3d x = Eigen::AngleAxisd(roll(rng), z) * x0;
    Eigen::Matrix3d R;
    R << x, z.cross(x), z;
    const IkResult ik = SolvePose(model, setup, at, R, IkOptions());
    if (ik.success) out.push_back(ik.q);
  }
  EXPECT_EQ(static_cast<int>(out.size()), n) << "views found by IK";
  return out;
}

// Every corner of every view as `truth` sees it, with noise of `sigma_px`
// (0: exact); corners outside the image are not seen.
inline std::vector<PixelSample> Observe(const RobotModel& truth,
                                 const std::vector<std::vector<double>>& views,
                                 double sigma_px,
                                 uint64_t seed) {
  const CameraIntrinsics camera = Intrinsics();
  const std::shared_ptr<const KinematicPath> path = FramePath(truth, "camera", "board");
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> noise(0.0, sigma_px > 0 ? sigma_px : 1.0);
  std::vector<PixelSample> out;
  for (const std::vector<double>& q : views) {
    const Eigen::Matrix4d T = path->Evaluate(truth, q.data());
    for (const Eigen::Vector3d& c : Corners()) {
      Eigen::Vector2d uv;
      if (!ProjectPoint(camera, T.topLeftCorner<3, 3>() * c + T.topRightCorner<3, 1>(), &uv)) continue;
      if (uv[0] < 0 || uv[1] < 0 || uv[0] > camera.width || uv[1] > camera.height) continue;
      PixelSample s;
      s.q = q;
      s.point = c;
      s.pixel = uv;
      if (sigma_px > 0) s.pixel += Eigen::Vector2d(noise(rng), noise(rng));
      s.noise = NoiseModel::Isotropic(sigma_px > 0 ? sigma_px : 0.3, 2);
      out.push_back(s);
    }
  }
  return out;
}

// An eye-in-hand problem on the nominal model (EyeInHandUr5(0)) from the
// pixels `samples` of the truth EyeInHandUr5(0.01): the camera's mount and
// the board's pose free, the intrinsics known.
inline CalibrationProblem HandEyeProblem(std::vector<PixelSample> samples) {
  const RobotModel nominal = EyeInHandUr5(0.0), truth = EyeInHandUr5(0.01);
  Dataset d = InMemoryDataset(
      "board",
      MakePixelBuilder(FramePath(nominal, "camera", "board"), "cam", Intrinsics(), std::move(samples), LossOptions()));
  d.truth = std::make_shared<RobotModel>(truth);
  d.own_truth = {Intrinsics().Focal(), Intrinsics().Distortion()};
  CalibrationProblem problem = MakeProblem(std::make_shared<RobotModel>(nominal), {d});
  for (const char* frame : {"camera", "board"}) {
    for (const Coordinate& c : MatchParameters(problem.layout, frame)) problem.parameters.free[c.block][c.index] = true;
  }
  return problem;
}

// The same from `views` views found from `seed`, with noise of `sigma_px`.
inline CalibrationProblem HandEyeProblem(int views, double sigma_px, uint64_t seed) {
  const RobotModel truth = EyeInHandUr5(0.01);
  return HandEyeProblem(Observe(truth, Views(truth, views, seed), sigma_px, seed + 100));
}

}  // namespace calib::test
