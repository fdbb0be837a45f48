#include "datasets/simulators/joint_errors.h"

#include "models/kinematic_path.h"

namespace calib {

bool JointErrorModel::IsValid(const RobotModel& robot, std::string* error) const {
  const int c = robot.ChainIndex(chain);
  if (c < 0) {
    *error = "no chain '" + chain + "'";
    return false;
  }
  const size_t n = robot.chains[c].joints.size();
  if (link_mass_kg.size() != n || compliance_rad_per_nm.size() != n || transmission_scale.size() != n) {
    *error = "link_mass_kg, compliance_rad_per_nm and transmission_scale need one value per joint of '" + chain + "'";
    return false;
  }
  Attachment a;
  if (!robot.FrameAttachment(payload_frame, &a)) {
    *error = "no frame '" + payload_frame + "'";
    return false;
  }
  return true;
}

std::vector<double> JointErrorModel::GravityTorques(const RobotModel& robot, const std::vector<double>& q) const {
  const int c = robot.ChainIndex(chain);
  const std::vector<int>& joints = robot.chains[c].joints;
  const int n = static_cast<int>(joints.size());
  // Frames 0..n of the chain (0: its base) and the payload frame.
  std::vector<Eigen::Matrix4d> T(n + 1);
  for (int k = 0; k <= n; ++k) {
    Attachment a;
    a.chain = c;
    a.num_links = k;
    T[k] = k == 0 ? robot.chains[c].T_root_base : KinematicPath(robot, Attachment(), a).Evaluate(robot, q.data());
  }
  Attachment pay;
  robot.FrameAttachment(payload_frame, &pay);
  const Eigen::Vector3d p_payload =
      KinematicPath(robot, Attachment(), pay).Evaluate(robot, q.data()).topRightCorner<3, 1>();
  std::vector<double> tau(n, 0.0);
  for (int k = 1; k <= n; ++k) {
    // Joint k turns about z of frame k-1 through its origin.
    const Eigen::Vector3d z = T[k - 1].block<3, 1>(0, 2), o = T[k - 1].topRightCorner<3, 1>();
    Eigen::Vector3d moment = (p_payload - o).cross(payload_kg * gravity);
    for (int j = k; j <= n; ++j) moment += (T[j].topRightCorner<3, 1>() - o).cross(link_mass_kg[j - 1] * gravity);
    tau[k - 1] = z.dot(moment);
  }
  return tau;
}

std::vector<double> JointErrorModel::Apply(const RobotModel& robot, const std::vector<double>& q) const {
  const std::vector<int>& joints = robot.chains[robot.ChainIndex(chain)].joints;
  const std::vector<double> tau = GravityTorques(robot, q);
  std::vector<double> out = q;
  for (size_t k = 0; k < joints.size(); ++k) {
    const int v = robot.joint_variable[joints[k]];
    out[v] = q[v] * (1.0 + transmission_scale[k]) + compliance_rad_per_nm[k] * tau[k];
  }
  return out;
}

nlohmann::json JointErrorModel::ToJson() const {
  return {{"chain", chain},
          {"payload_frame", payload_frame},
          {"link_mass_kg", link_mass_kg},
          {"payload_kg", payload_kg},
          {"compliance_rad_per_nm", compliance_rad_per_nm},
          {"transmission_scale", transmission_scale},
          {"gravity", {gravity.x(), gravity.y(), gravity.z()}}};
}

JointErrorModel WamJointErrors(double compliance_factor, double stretch_factor) {
  JointErrorModel m;
  // Barrett WAM link masses (approximate, lumped at the distal frames).
  m.link_mass_kg = {0.0, 3.9, 1.8, 2.4, 0.4, 0.5, 0.1};
  m.payload_kg = 1.3;  // BH-280 hand and the foam cube
  // Cable-driven shoulder and elbow are the softest.
  for (double c : {8e-4, 8e-4, 1.2e-3, 1.2e-3, 2e-3, 2e-3, 2e-3})
    m.compliance_rad_per_nm.push_back(compliance_factor * c);
  for (double s : {0.004, -0.005, 0.006, 0.005, -0.003, 0.004, 0.002})
    m.transmission_scale.push_back(stretch_factor * s);
  return m;
}

}  // namespace calib
