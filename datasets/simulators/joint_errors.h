// Non-geometric errors of the seed-002 arm (seed 002, II.A), part of the
// simulated "true" robot: cable stretch between the motor encoders and the
// joints (a transmission-ratio error per joint) and joint deflection under
// gravity load (compliance). Both depend on the configuration only, not on
// the history of the motion:
//   q_joint = q_encoder (1 + scale_i) + compliance_i tau_i(q_encoder)
// tau_i: the gravity torque about joint i from point masses at the link frames
// and a payload (hand and cube) at the hand frame.
#pragma once

#include <Eigen/Core>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "models/robot_model.h"

namespace calib {

struct JointErrorModel {
  std::string chain = "arm";
  std::string payload_frame = "hand";
  std::vector<double> link_mass_kg;  // per joint of the chain, at the frame after it
  double payload_kg = 0;
  std::vector<double> compliance_rad_per_nm;  // per joint
  std::vector<double> transmission_scale;     // per joint (cable stretch), e.g. 0.004
  Eigen::Vector3d gravity = Eigen::Vector3d(0, 0, -9.81);

  bool IsValid(const RobotModel& robot, std::string* error) const;
  // Torque that gravity exerts about each joint axis of the chain [N m].
  std::vector<double> GravityTorques(const RobotModel& robot, const std::vector<double>& q) const;
  // The joint angles the robot really has when its encoders read q (all model
  // variables; those of other chains are returned unchanged).
  std::vector<double> Apply(const RobotModel& robot, const std::vector<double>& q) const;
  nlohmann::json ToJson() const;
};

// A WAM-like arm: link masses of the Barrett WAM (lumped), a 1.3 kg hand and
// cube, compliance and cable-stretch scaled by the two factors (1 = the
// default sizes, 0 = none).
JointErrorModel WamJointErrors(double compliance_factor, double stretch_factor);

}  // namespace calib
