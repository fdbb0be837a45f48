// A three-joint planar arm built in memory, its tool point by hand, and a
// small calibration problem over it (a position dataset and a planar one),
// for the tests of the engine's assembly and evaluation.
#pragma once

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <memory>
#include <string>
#include <vector>

#include "calib/engine/calibration_problem.h"
#include "datasets/dataset.h"
#include "problems/planar/planar_kind.h"
#include "problems/position/position_builder.h"

namespace calib::test {

// Three revolute DH joints with alpha = 0 (every axis along z), a tool 5 cm
// along the last link and 2 cm off it, and a frame that nothing measures.
// Blocks: j1, j2, j3 (0-2), tool translation and rotation (3, 4), spare (5, 6).
inline RobotModel PlanarArm() {
  RobotModel m;
  m.name = "planar_arm";
  const double a[3] = {0.4, 0.3, 0.2}, d[3] = {0.1, 0.0, 0.0}, offset[3] = {0.0, 0.1, -0.2};
  for (int i = 0; i < 3; ++i) {
    Joint j;
    j.name = "j" + std::to_string(i + 1);
    j.variable = "q" + std::to_string(i + 1);
    j.p = {a[i], d[i], 0.0, offset[i], 0, 0, 0};
    j.lower = -3;
    j.upper = 3;
    m.joints.push_back(j);
  }
  Chain arm;
  arm.name = "arm";
  arm.joints = {0, 1, 2};
  m.chains.push_back(arm);
  Frame tool;
  tool.name = "tool";
  tool.parent_joint = 2;
  tool.translation = {0.05, 0.02, 0.0};
  Frame spare;
  spare.name = "spare";
  spare.parent_joint = 0;
  m.frames = {tool, spare};
  std::string error;
  if (!m.Finalize(&error)) ADD_FAILURE() << error;
  return m;
}

// The tool point in the root frame, by hand: with alpha = 0 every link turns
// about z, so p = sum_i Rz(T_i) (a_i, 0, d_i) + Rz(T_3) t, T_i = sum_{k<=i}
// (q_k + offset_k), t the tool's translation. The tool's rotation does not
// move its origin. `v`: values in the arm's block order.
inline Eigen::Vector3d ToolByHand(const ParameterValues& v, const std::vector<double>& q) {
  Eigen::Vector3d p = Eigen::Vector3d::Zero();
  double angle = 0;
  for (int i = 0; i < 3; ++i) {
    angle += q[i] + v[i][kDhOffset];
    p += Eigen::AngleAxisd(angle, Eigen::Vector3d::UnitZ()) * Eigen::Vector3d(v[i][kDhA], 0, v[i][kDhD]);
  }
  return p + Eigen::AngleAxisd(angle, Eigen::Vector3d::UnitZ()) * Eigen::Vector3d(v[3][0], v[3][1], v[3][2]);
}

// Configuration k of a fixed list.
inline std::vector<double> ArmPose(int k) { return {0.3 * k - 0.5, 0.7 - 0.2 * k, 0.15 * k + 0.05}; }

// The values the measurements are made with: the nominal arm a little off.
inline ParameterValues ArmTruth(const RobotModel& m) {
  ParameterValues v = m.Values();
  v[0][kDhA] += 0.002;
  v[1][kDhOffset] += 0.01;
  v[3][0] -= 0.003;
  return v;
}

struct ArmPositionSample {
  double weight;
  Eigen::Vector3d sigma_m;  // per axis
};
// Five tool positions measured at the true values, each with its weight and noise.
inline const std::vector<ArmPositionSample>& ArmPositionNoise() {
  static const std::vector<ArmPositionSample> noise = {{1.0, {1e-3, 1e-3, 1e-3}},
                                                       {2.0, {1e-3, 1e-3, 1e-3}},
                                                       {0.5, {1e-3, 2e-3, 5e-4}},
                                                       {1.0, {2e-3, 2e-3, 2e-3}},
                                                       {4.0, {1e-3, 1e-3, 1e-3}}};
  return noise;
}

inline std::vector<PointSample> ArmPositionSamples(const RobotModel& m) {
  std::vector<PointSample> samples;
  for (size_t k = 0; k < ArmPositionNoise().size(); ++k) {
    const ArmPositionSample& n = ArmPositionNoise()[k];
    samples.emplace_back(ArmPose(static_cast<int>(k)),
                         ToolByHand(ArmTruth(m), ArmPose(static_cast<int>(k))),
                         n.weight,
                         NoiseModel::PerAxis(n.sigma_m));
  }
  return samples;
}

// Two planes, n . x = d: a table (z = 0.1) and a wall (x = 0.6, truly at
// 0.602). Four touches at the true values, each with the probe's measured
// signed distance from its true plane; the first on the wall, so that the
// planes are used in the reverse of their layout order.
inline constexpr double kPlaneSigma_m = 2e-4;
inline std::vector<Plane> ArmPlanes() {
  return {{"table", Eigen::Vector3d::UnitZ(), 0.1}, {"wall", Eigen::Vector3d::UnitX(), 0.6}};
}
inline const std::vector<int>& ArmTouchPlanes() {
  static const std::vector<int> planes = {1, 0, 1, 0};
  return planes;
}
inline std::vector<PlaneSample> ArmTouches() {
  const std::vector<Plane> truth = {{"table", Eigen::Vector3d::UnitZ(), 0.1},
                                    {"wall", Eigen::Vector3d::UnitX(), 0.602}};
  const ParameterValues v = ArmTruth(PlanarArm());
  std::vector<PlaneSample> samples;
  for (size_t k = 0; k < ArmTouchPlanes().size(); ++k) {
    const std::vector<double> q = ArmPose(static_cast<int>(k) + 5);
    const Plane& plane = truth[ArmTouchPlanes()[k]];
    const double distance = plane.normal.dot(ToolByHand(v, q)) - plane.offset_m;
    samples.emplace_back(q, ArmTouchPlanes()[k], distance, 1.0 + k, NoiseModel::Isotropic(kPlaneSigma_m, 1));
  }
  return samples;
}

// The arm with a position dataset of the tool and a planar one (with
// `touch_loss`); nothing free.
inline CalibrationProblem ArmProblem(const LossOptions& touch_loss = LossOptions()) {
  const auto m = std::make_shared<RobotModel>(PlanarArm());
  std::vector<Dataset> datasets;
  datasets.push_back(InMemoryDataset("tracker", MakePositionBuilder(*m, "tool", "root", ArmPositionSamples(*m))));
  datasets.push_back(InMemoryDataset(
      "planes", MakePlanarBuilder(FramePath(*m, "root", "tool"), ArmPlanes(), ArmTouches(), touch_loss)));
  return MakeProblem(m, std::move(datasets));
}

// Frees the coordinates whose names match any of `patterns`.
inline void Free(CalibrationProblem* p, const std::vector<std::string>& patterns) {
  for (const std::string& pattern : patterns) {
    for (const Coordinate& c : MatchParameters(p->layout, pattern)) p->parameters.free[c.block][c.index] = true;
  }
}

// Every residual of ArmProblem() by hand at `v` (model blocks, then the
// planes' normal and offset: table 7, 8; wall 9, 10): the positions' W (p -
// m) with W = diag(sqrt(w) / sigma), then the touches' sqrt(w) / sigma (n .
// p - d - s).
inline std::vector<double> ArmResidualsByHand(const ParameterValues& v) {
  const RobotModel m = PlanarArm();
  std::vector<double> r;
  const std::vector<PointSample> positions = ArmPositionSamples(m);
  for (size_t k = 0; k < positions.size(); ++k) {
    const ArmPositionSample& n = ArmPositionNoise()[k];
    const Eigen::Vector3d e = ToolByHand(v, positions[k].q) - positions[k].target;
    for (int i = 0; i < 3; ++i) r.push_back(std::sqrt(n.weight) / n.sigma_m[i] * e[i]);
  }
  const std::vector<PlaneSample> touches = ArmTouches();
  for (const PlaneSample& t : touches) {
    const int normal = 7 + 2 * t.plane;
    const Eigen::Vector3d n(v[normal][0], v[normal][1], v[normal][2]);
    const double h = n.dot(ToolByHand(v, t.q)) - v[normal + 1][0];
    r.push_back(std::sqrt(t.weight) / kPlaneSigma_m * (h - t.distance_m));
  }
  return r;
}

}  // namespace calib::test
