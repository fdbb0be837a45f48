// Non-geometric joint errors: gravity torques equal the derivative of the
// potential energy (finite differences), and the joint error model maps
// encoder readings to joint angles as stated.
#include "datasets/simulators/joint_errors.h"

#include <gtest/gtest.h>

#include "datasets/io/robot_io.h"
#include "models/kinematic_path.h"
#include "tests/test_util.h"

namespace calib {
namespace {

// -U(q) = sum m g . p(q): its derivative is the gravity torque.
double NegativePotential(const RobotModel& robot, const JointErrorModel& m, const std::vector<double>& q) {
  const int c = robot.ChainIndex(m.chain);
  double e = 0;
  for (size_t k = 1; k <= robot.chains[c].joints.size(); ++k) {
    Attachment a;
    a.chain = c;
    a.num_links = static_cast<int>(k);
    e += m.link_mass_kg[k - 1] *
         m.gravity.dot(KinematicPath(robot, Attachment(), a).Evaluate(robot, q.data()).topRightCorner<3, 1>());
  }
  Attachment pay;
  robot.FrameAttachment(m.payload_frame, &pay);
  return e +
         m.payload_kg *
             m.gravity.dot(KinematicPath(robot, Attachment(), pay).Evaluate(robot, q.data()).topRightCorner<3, 1>());
}

TEST(JointErrors, GravityTorquesAreTheGradientOfThePotential) {
  const RobotModel robot = LoadRobotModel(test::Source("models/robots/arms_robot.json"));
  const JointErrorModel m = WamJointErrors(1, 1);
  std::string error;
  ASSERT_TRUE(m.IsValid(robot, &error)) << error;
  std::vector<double> q(robot.variables.size(), 0.0);
  const double config[7] = {0.3, 0.9, -0.2, 1.7, 0.4, 0.6, -0.5};
  const std::vector<int>& joints = robot.chains[robot.ChainIndex("arm")].joints;
  for (int k = 0; k < 7; ++k) q[robot.joint_variable[joints[k]]] = config[k];
  const std::vector<double> tau = m.GravityTorques(robot, q);
  for (int k = 0; k < 7; ++k) {
    std::vector<double> qp = q, qm = q;
    const double h = 1e-6;
    qp[robot.joint_variable[joints[k]]] += h;
    qm[robot.joint_variable[joints[k]]] -= h;
    const double numeric = (NegativePotential(robot, m, qp) - NegativePotential(robot, m, qm)) / (2 * h);
    EXPECT_NEAR(tau[k], numeric, 1e-6 * (1 + std::abs(numeric))) << "joint " << k + 1;
  }
  EXPECT_GT(std::abs(tau[1]), 5.0);  // the shoulder carries the arm: several N m
  EXPECT_NEAR(tau[0], 0.0, 1e-9);    // the base axis is vertical: no gravity torque
}

TEST(JointErrors, ApplyCombinesStretchAndCompliance) {
  const RobotModel robot = LoadRobotModel(test::Source("models/robots/arms_robot.json"));
  const JointErrorModel m = WamJointErrors(1, 1), none = WamJointErrors(0, 0);
  std::vector<double> q(robot.variables.size(), 0.0);
  const std::vector<int>& joints = robot.chains[robot.ChainIndex("arm")].joints;
  q[robot.joint_variable[joints[1]]] = 0.9;
  q[robot.joint_variable[joints[3]]] = 1.7;
  EXPECT_EQ(none.Apply(robot, q), q);
  const std::vector<double> real = m.Apply(robot, q), tau = m.GravityTorques(robot, q);
  for (int k = 0; k < 7; ++k) {
    const int v = robot.joint_variable[joints[k]];
    EXPECT_NEAR(real[v], q[v] * (1 + m.transmission_scale[k]) + m.compliance_rad_per_nm[k] * tau[k], 1e-15);
  }
  EXPECT_EQ(real[robot.VariableIndex("neck_pan1")], q[robot.VariableIndex("neck_pan1")]);
}

}  // namespace
}  // namespace calib
