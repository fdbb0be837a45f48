// Arm and gaze inverse kinematics on the seed-2 robot: targets on the table
// are reached with the top-down orientation, the redundancy is a function of
// the target (same target, same angles; nearby targets, nearby angles), and
// the neck puts a target on the camera's optical axis.
#include "datasets/simulators/inverse_kinematics.h"

#include <gtest/gtest.h>

#include "datasets/camera_arm/hand_eye_simulator.h"
#include "datasets/io/robot_io.h"
#include "tests/test_util.h"

namespace calib {
namespace {

// The seed-2 robot with the simulator's paths, variables and rest posture.
struct Arms : HandEyeKinematics {
  Arms() : Arms(LoadRobotModel(test::Source("models/robots/arms_robot.json"))) {}
  explicit Arms(RobotModel m) : HandEyeKinematics(MakeHandEyeKinematics(m)), model(std::move(m)) {}
  RobotModel model;
};

Eigen::Matrix3d TopDown() {
  Eigen::Matrix3d R;
  R << -1, 0, 0, 0, 1, 0, 0, 0, -1;  // hand z down, x towards the robot
  return R;
}

TEST(InverseKinematics, ArmReachesTableTargetsTopDown) {
  const Arms a;
  IkOptions o;
  int reached = 0;
  for (double x : {0.45, 0.65}) {
    for (double y : {-0.3, 0.0, 0.3}) {
      const Eigen::Vector3d p(x, y, -0.19);
      // The rest posture faces the target (the redundancy as a function of it).
      std::vector<double> rest = a.rest;
      rest[a.arm_vars[0]] = std::atan2(y, x);
      const IkResult r = SolvePose(a.model, {a.hand, a.arm_vars, rest}, p, TopDown(), o);
      if (!r.success) continue;
      ++reached;
      const Eigen::Matrix4d T = a.hand.Evaluate(a.model, r.q.data());
      EXPECT_LT((T.topRightCorner<3, 1>() - p).norm(), 1e-6);
      EXPECT_LT((T.topLeftCorner<3, 3>() - TopDown()).norm(), 1e-4);
      for (int v : a.arm_vars) {
        EXPECT_GE(r.q[v], a.model.variables[v].lower);
        EXPECT_LE(r.q[v], a.model.variables[v].upper);
      }
    }
  }
  EXPECT_EQ(reached, 6);
}

TEST(InverseKinematics, RedundancyIsAFunctionOfTheTarget) {
  const Arms a;
  IkOptions o;
  const Eigen::Vector3d p(0.55, 0.1, -0.19);
  const IkSetup arm{a.hand, a.arm_vars, a.rest};
  const IkResult r1 = SolvePose(a.model, arm, p, TopDown(), o);
  const IkResult r2 = SolvePose(a.model, arm, p, TopDown(), o);
  const IkResult r3 = SolvePose(a.model, arm, p + Eigen::Vector3d(0.005, 0, 0), TopDown(), o);
  ASSERT_TRUE(r1.success && r3.success);
  double same = 0, near = 0;
  for (int v : a.arm_vars) {
    same = std::max(same, std::abs(r1.q[v] - r2.q[v]));
    near = std::max(near, std::abs(r1.q[v] - r3.q[v]));
  }
  EXPECT_EQ(same, 0.0);
  EXPECT_LT(near, 0.05);  // 5 mm moves no joint by more than ~3 degrees
}

TEST(InverseKinematics, NeckPointsTheCameraAtTheTarget) {
  const Arms a;
  IkOptions o;
  for (const Eigen::Vector3d& t : {Eigen::Vector3d(0.5, -0.3, -0.25), Eigen::Vector3d(0.8, 0.3, -0.25)}) {
    const IkResult r = SolveGaze(a.model, {a.camera, a.neck_vars, a.rest}, t, o);
    ASSERT_TRUE(r.success);
    const Eigen::Matrix4d T = a.camera.Evaluate(a.model, r.q.data());
    const Eigen::Vector3d c = T.topLeftCorner<3, 3>().transpose() * (t - T.topRightCorner<3, 1>());
    EXPECT_GT(c.z(), 0.3);
    EXPECT_LT(std::hypot(c.x(), c.y()) / c.z(), 1e-6);
  }
}

}  // namespace
}  // namespace calib
