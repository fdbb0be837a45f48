#include "models/kinematic_path.h"

#include <algorithm>

#include "models/base/errors.h"

namespace calib {
namespace {

// The joints from the root up to an attachment.
std::vector<int> RootPath(const RobotModel& model, const Attachment& a) {
  if (a.chain < 0) return {};
  const std::vector<int>& joints = model.chains[a.chain].joints;
  return std::vector<int>(joints.begin(), joints.begin() + a.num_links);
}

Eigen::Matrix4d BaseOf(const RobotModel& model, const Attachment& a) {
  return a.chain < 0 ? Eigen::Matrix4d::Identity() : model.chains[a.chain].T_root_base;
}

}  // namespace

KinematicPath::KinematicPath(const RobotModel& model, const Attachment& from, const Attachment& to)
    : local_(model.NumBlocks(), -1), from_frame_(from.frame), to_frame_(to.frame) {
  const std::vector<int> up = RootPath(model, from);
  const std::vector<int> down = RootPath(model, to);
  const Eigen::Matrix4d base_from = BaseOf(model, from);
  const Eigen::Matrix4d base_to = BaseOf(model, to);
  // Links shared by both root paths (same base, same joints) cancel.
  size_t common = 0;
  if (base_from == base_to) {
    while (common < up.size() && common < down.size() && up[common] == down[common]) ++common;
  }
  // T_from_to = F_from^-1 * A_k^-1 ... A_{c+1}^-1 * [base_from^-1 base_to]
  //             * B_{c+1} ... B_l * F_to
  if (from.frame >= 0) AddFrame(model, from.frame, true);
  for (size_t i = up.size(); i > common; --i) AddLink(model, up[i - 1], true);
  if (common == 0) AddFixed(RigidInverse<double>(base_from) * base_to);
  for (size_t i = common; i < down.size(); ++i) AddLink(model, down[i], false);
  if (to.frame >= 0) AddFrame(model, to.frame, false);
}

void KinematicPath::AddFixed(const Eigen::Matrix4d& m) {
  if (m == Eigen::Matrix4d::Identity()) return;
  if (!steps_.empty() && steps_.back().kind == PathStep::kFixed) {
    steps_.back().fixed = steps_.back().fixed * m;
    return;
  }
  PathStep s;
  s.fixed = m;
  steps_.push_back(s);
}

void KinematicPath::UseBlock(const RobotModel& model, int block) {
  if (local_[block] >= 0) return;
  local_[block] = static_cast<int>(blocks_.size());
  blocks_.push_back(block);
  block_sizes_.push_back(model.BlockSize(block));
}

void KinematicPath::AddLink(const RobotModel& model, int joint, bool reversed) {
  PathStep s;
  s.kind = PathStep::kLink;
  s.block = model.JointBlock(joint);
  s.variable = model.joint_variable[joint];
  s.reversed = reversed;
  const Joint& j = model.joints[joint];
  s.convention = j.convention;
  s.type = j.type;
  s.axis = j.axis;
  s.origin_rotation = j.origin_rotation;
  if (s.variable >= 0) {
    auto it = std::find(variables_.begin(), variables_.end(), s.variable);
    s.local_variable = static_cast<int>(it - variables_.begin());
    if (it == variables_.end()) variables_.push_back(s.variable);
  }
  UseBlock(model, s.block);
  steps_.push_back(s);
}

void KinematicPath::AddFrame(const RobotModel& model, int frame, bool inverse) {
  PathStep s;
  s.kind = PathStep::kFrame;
  s.block = model.TranslationBlock(frame);
  s.reversed = inverse;
  UseBlock(model, s.block);
  UseBlock(model, s.block + 1);
  steps_.push_back(s);
}

std::vector<double> KinematicPath::LocalAngles(const std::vector<double>& q) const {
  std::vector<double> local;
  for (int v : variables_) local.push_back(q[v]);
  return local;
}

std::vector<std::vector<double>> KinematicPath::BlockValues(const RobotModel& model) const {
  std::vector<std::vector<double>> values;
  for (int b : blocks_) {
    const double* data = model.BlockData(b);
    values.emplace_back(data, data + model.BlockSize(b));
  }
  return values;
}

Eigen::Matrix4d KinematicPath::Evaluate(const RobotModel& model, const double* q) const {
  std::vector<const double*> values;
  for (int b : blocks_) values.push_back(model.BlockData(b));
  return Evaluate<double>(values.data(), q);
}

Eigen::Matrix4d KinematicPath::Evaluate(const ParameterValues& values, const double* q) const {
  std::vector<const double*> v;
  for (int b : blocks_) v.push_back(values[b].data());
  return Evaluate<double>(v.data(), q);
}

std::shared_ptr<const KinematicPath> FramePath(const RobotModel& model,
                                               const std::string& from,
                                               const std::string& to) {
  Attachment a, b;
  if (!model.FrameAttachment(from, &a)) throw InputError("robot '" + model.name + "' has no frame '" + from + "'");
  if (!model.FrameAttachment(to, &b)) throw InputError("robot '" + model.name + "' has no frame '" + to + "'");
  return std::make_shared<KinematicPath>(model, a, b);
}

}  // namespace calib
