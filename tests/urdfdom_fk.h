// Forward kinematics composed directly from urdfdom's own parse of a URDF
// (its quaternions and axes), link by link: an FK the engine's reader and
// kinematics do not share, for tests that judge them.
#pragma once

#include <urdf_parser/urdf_parser.h>

#include <Eigen/Geometry>
#include <map>
#include <string>
#include <vector>

#include "models/robot_model.h"

namespace calib::test {

// `q` (in `m`'s variable order) by variable name, as UrdfdomFk takes it.
inline std::map<std::string, double> ByName(const RobotModel& m, const std::vector<double>& q) {
  std::map<std::string, double> named;
  for (size_t v = 0; v < q.size(); ++v) named[m.variables[v].name] = q[v];
  return named;
}

// The pose of link `tip` in the URDF's root link at joint values `q` (by joint name).
inline Eigen::Matrix4d UrdfdomFk(const urdf::ModelInterface& u,
                                 const std::string& tip,
                                 const std::map<std::string, double>& q) {
  std::vector<urdf::JointConstSharedPtr> joints;
  for (urdf::LinkConstSharedPtr l = u.getLink(tip); l->parent_joint; l = u.getLink(l->parent_joint->parent_link_name)) {
    joints.insert(joints.begin(), l->parent_joint);
  }
  Eigen::Affine3d T = Eigen::Affine3d::Identity();
  for (const urdf::JointConstSharedPtr& j : joints) {
    const urdf::Pose& o = j->parent_to_joint_origin_transform;
    T = T * Eigen::Translation3d(o.position.x, o.position.y, o.position.z) *
        Eigen::Quaterniond(o.rotation.w, o.rotation.x, o.rotation.y, o.rotation.z);
    if (j->type == urdf::Joint::REVOLUTE || j->type == urdf::Joint::CONTINUOUS) {
      T = T * Eigen::AngleAxisd(q.at(j->name), Eigen::Vector3d(j->axis.x, j->axis.y, j->axis.z).normalized());
    }
  }
  return T.matrix();
}

}  // namespace calib::test
