#include "models/kinematic_path.h"

#include <algorithm>

namespace calib {
namespace {

// The joints from the root up to an attachment, and the base they start from.
std::vector<int> RootPath(const RobotModel& model, const Attachment& a) {
  if (a.chain < 0) return {};
  const std::vector<int>& joints = model.chains[a.chain].joints;
  return std::vector<int>(joints.begin(), joints.begin() + a.num_links);
}

Eigen::Matrix4d BaseOf(const RobotModel& model, const Attachment& a) {
  return a.chain < 0 ? Eigen::Matrix4d::Identity() : model.chains[a.chain].T_root_base;
}

}  // namespace

KinematicPath::KinematicPath(const RobotModel& model,
                             const Attachment& from,
                             const Attachment& to) {
  const std::vector<int> up = RootPath(model, from);
  const std::vector<int> down = RootPath(model, to);
  const Eigen::Matrix4d base_from = BaseOf(model, from);
  const Eigen::Matrix4d base_to = BaseOf(model, to);
  // Links shared by both root paths (same base, same joints) cancel.
  size_t common = 0;
  if (base_from == base_to) {
    while (common < up.size() && common < down.size() && up[common] == down[common]) ++common;
  }
  // T_from_to = T_point_link(from) * A_k^-1 ... A_{c+1}^-1 * [base_from^-1 base_to]
  //             * B_{c+1} ... B_l * T_link_point(to)
  AddFixed(RigidInverse<double>(from.T_link_point));
  for (size_t i = up.size(); i > common; --i) AddLink(model, up[i - 1], true);
  if (common == 0) AddFixed(RigidInverse<double>(base_from) * base_to);
  for (size_t i = common; i < down.size(); ++i) AddLink(model, down[i], false);
  AddFixed(to.T_link_point);
}

void KinematicPath::AddFixed(const Eigen::Matrix4d& m) {
  if (m == Eigen::Matrix4d::Identity()) return;
  if (!steps_.empty() && !steps_.back().is_link) {
    steps_.back().fixed = steps_.back().fixed * m;
    return;
  }
  PathStep s;
  s.fixed = m;
  steps_.push_back(s);
}

void KinematicPath::AddLink(const RobotModel& model, int joint, bool reversed) {
  auto it = std::find(joints_.begin(), joints_.end(), joint);
  PathStep s;
  s.is_link = true;
  s.block = static_cast<int>(it - joints_.begin());
  if (it == joints_.end()) joints_.push_back(joint);
  s.variable = model.joint_variable[joint];
  s.reversed = reversed;
  steps_.push_back(s);
}

std::vector<int> KinematicPath::Variables() const {
  std::vector<int> vars;
  for (const PathStep& s : steps_) {
    if (s.is_link && std::find(vars.begin(), vars.end(), s.variable) == vars.end()) {
      vars.push_back(s.variable);
    }
  }
  return vars;
}

Eigen::Matrix4d KinematicPath::Evaluate(const RobotModel& model, const double* q) const {
  std::vector<const double*> blocks;
  for (int j : joints_) blocks.push_back(model.joints[j].dh.data());
  return Evaluate<double>(blocks.data(), q);
}

}  // namespace calib
