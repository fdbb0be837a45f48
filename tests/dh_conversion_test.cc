// Standard DH from any serial model (models/dh_conversion.h): the UR5 written
// as URDF origins gives back its published DH lengths; calibrated models of
// every convention convert with the same forward kinematics (checked here at
// random configurations, apart from the conversion's own check); nearly
// parallel axes are named; what a DH table cannot hold is refused by reason.
#include "models/dh_conversion.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "datasets/io/robot_io.h"
#include "models/kinematic_path.h"
#include "tests/test_util.h"

namespace calib {
namespace {

using test::Source;

Eigen::Matrix4d Pose(const RobotModel& m, const std::string& frame, const std::vector<double>& q) {
  Attachment a;
  EXPECT_TRUE(m.FrameAttachment(frame, &a)) << frame;
  return KinematicPath(m, Attachment(), a).Evaluate(m, q.data());
}

// The largest difference of every frame's pose over random configurations.
double FkDifference(const RobotModel& a, const RobotModel& b, uint64_t seed) {
  std::mt19937_64 rng(seed);
  double worst = 0;
  for (int i = 0; i < 100; ++i) {
    std::vector<double> q;
    for (const Variable& v : a.variables) q.push_back(std::uniform_real_distribution<double>(v.lower, v.upper)(rng));
    std::vector<double> qb(b.variables.size());
    for (size_t v = 0; v < a.variables.size(); ++v) qb[b.VariableIndex(a.variables[v].name)] = q[v];
    for (const Frame& f : a.frames) {
      worst = std::max(worst, (Pose(a, f.name, q) - Pose(b, f.name, qb)).cwiseAbs().maxCoeff());
    }
  }
  return worst;
}

RobotModel Perturbed(RobotModel m, uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (Joint& j : m.joints)
    PerturbJoint(
        5e-4, 1e-3, [&](double x) { return x * u(rng); }, &j);
  return m;
}

TEST(DhConversion, TheUr5UrdfGivesItsPublishedDh) {
  const RobotModel urdf = LoadRobotModel(Source("models/robots/ur5.urdf"));
  const DhConversion c = ConvertToDh(urdf);
  ASSERT_TRUE(c.ok) << c.reason;
  EXPECT_LT(FkDifference(urdf, c.model, 1), 1e-12);
  // Published UR5 DH (docs/reference.md §4): |a2| 425, |a3| 392.25, d1 89.159, d4 109.15, d5 94.65, d6 82.3 mm;
  // alpha1 = alpha4 = 90 deg, alpha5 = -90 deg (signs follow the chosen x axes).
  const double a[6] = {0, 0.425, 0.39225, 0, 0, 0}, d[6] = {0.089159, 0, 0, 0.10915, 0.09465, 0.0823};
  const double alpha[6] = {M_PI / 2, 0, 0, M_PI / 2, M_PI / 2, 0};
  ASSERT_EQ(c.model.joints.size(), 6u);
  for (int i = 0; i < 6; ++i) {
    SCOPED_TRACE(i);
    EXPECT_NEAR(std::abs(c.model.joints[i].p[kDhA]), a[i], 1e-12);
    EXPECT_NEAR(std::abs(c.model.joints[i].p[kDhD]), d[i], 1e-12);
    EXPECT_NEAR(std::abs(c.model.joints[i].p[kDhAlpha]), alpha[i], 1e-12);
  }
  EXPECT_TRUE(c.near_parallel.empty());  // exactly parallel: d = 0, nothing far off
  EXPECT_LT((c.model.chains[0].T_root_base - Eigen::Matrix4d::Identity()).cwiseAbs().maxCoeff(), 1e-12);
}

TEST(DhConversion, CalibratedModelsOfEveryConventionKeepTheirKinematics) {
  for (const char* file :
       {"models/robots/ur5.urdf", "models/robots/ur5_hayati.json", "models/robots/ur5_tracker.json"}) {
    SCOPED_TRACE(file);
    const RobotModel m = Perturbed(LoadRobotModel(Source(file)), 7);
    const DhConversion c = ConvertToDh(m);
    ASSERT_TRUE(c.ok) << c.reason;
    EXPECT_LT(FkDifference(m, c.model, 2), 1e-9);
    for (const Joint& j : c.model.joints) EXPECT_EQ(j.convention, Convention::kDh);
  }
}

TEST(DhConversion, NearlyParallelAxesAreNamed) {
  // The URDF's parallel axes 2-4 tilted by the perturbation: DH puts their
  // common normals far off.
  const RobotModel m = Perturbed(LoadRobotModel(Source("models/robots/ur5.urdf")), 7);
  const DhConversion c = ConvertToDh(m);
  ASSERT_TRUE(c.ok) << c.reason;
  ASSERT_GE(c.near_parallel.size(), 1u);
  for (const NearParallelAxes& p : c.near_parallel) {
    EXPECT_LT(p.angle_rad, 0.01);
    EXPECT_GT(p.distance_m, 0.01);
    EXPECT_TRUE((p.first == "shoulder_lift_joint" && p.second == "elbow_joint") ||
                (p.first == "elbow_joint" && p.second == "wrist_1_joint"))
        << p.first << " " << p.second;
  }
}

TEST(DhConversion, AxesThatNearlyMeetKeepTheSignsOfAxesThatMeet) {
  const RobotModel nominal = LoadRobotModel(Source("models/robots/ur5.urdf"));
  const DhConversion a = ConvertToDh(nominal), b = ConvertToDh(Perturbed(nominal, 7));
  ASSERT_TRUE(a.ok && b.ok);
  for (const char* joint : {"shoulder_pan_joint", "wrist_2_joint"}) {
    const int j = a.model.JointIndex(joint);
    EXPECT_NEAR(b.model.joints[j].p[kDhAlpha], a.model.joints[j].p[kDhAlpha], 0.01) << joint;
    EXPECT_NEAR(b.model.joints[j].p[kDhA], a.model.joints[j].p[kDhA], 0.002) << joint;
  }
}

TEST(DhConversion, WhatATableCannotHoldIsRefused) {
  const DhConversion branched = ConvertToDh(LoadRobotModel(Source("models/robots/icub_v1.json")));
  EXPECT_FALSE(branched.ok);
  EXPECT_NE(branched.reason.find("chains"), std::string::npos) << branched.reason;
}

}  // namespace
}  // namespace calib
