#include "models/robot_model.h"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <random>
#include <set>

#include "models/base/plausible.h"
#include "models/kinematic_path.h"
#include "models/transform.h"

namespace calib {
namespace {

template <typename Item>
int IndexByName(const std::vector<Item>& items, const std::string& name) {
  for (size_t i = 0; i < items.size(); ++i) {
    if (items[i].name == name) return static_cast<int>(i);
  }
  return -1;
}

// Errors start with the field in robot.json's terms ("joints[5].name: ..."),
// the format the model is read from and written in.
std::string Field(const char* list, size_t i, const char* key) {
  return std::string(list) + "[" + std::to_string(i) + "]" + (key[0] ? "." : "") + key + ": ";
}

template <typename Item>
bool UniqueNames(const std::vector<Item>& items, const char* list, const char* what, std::string* error) {
  std::set<std::string> seen;
  for (size_t i = 0; i < items.size(); ++i) {
    const Item& item = items[i];
    if (item.name.empty()) {
      *error = Field(list, i, "name") + what + " with an empty name";
      return false;
    }
    const std::string problem = plausible::NameProblem(item.name);
    if (!problem.empty()) {
      *error = Field(list, i, "name") + "the " + what + " name holds " + problem;
      return false;
    }
    if (!seen.insert(item.name).second) {
      *error = Field(list, i, "name") + "duplicate " + what + " name '" + item.name + "'";
      return false;
    }
  }
  return true;
}

}  // namespace

int RobotModel::JointIndex(const std::string& n) const { return IndexByName(joints, n); }
int RobotModel::ChainIndex(const std::string& n) const { return IndexByName(chains, n); }
int RobotModel::FrameIndex(const std::string& n) const { return IndexByName(frames, n); }
int RobotModel::VariableIndex(const std::string& n) const { return IndexByName(variables, n); }
int RobotModel::PatchIndex(const std::string& n) const { return IndexByName(skin, n); }

bool RobotModel::FindTaxel(int id, int* patch, int* taxel) const {
  for (size_t p = 0; p < skin.size(); ++p) {
    for (size_t t = 0; t < skin[p].taxels.size(); ++t) {
      if (skin[p].taxels[t].id == id) {
        *patch = static_cast<int>(p);
        *taxel = static_cast<int>(t);
        return true;
      }
    }
  }
  return false;
}

Attachment RobotModel::JointAttachment(int joint) const {
  Attachment a;
  for (size_t c = 0; c < chains.size(); ++c) {
    for (size_t k = 0; k < chains[c].joints.size(); ++k) {
      if (chains[c].joints[k] == joint) {
        a.chain = static_cast<int>(c);
        a.num_links = static_cast<int>(k) + 1;
        return a;
      }
    }
  }
  return a;  // Finalize() guarantees every joint is in a chain.
}

bool RobotModel::FrameAttachment(const std::string& frame, Attachment* out) const {
  if (frame == "root") {
    *out = Attachment();
    return true;
  }
  const int f = FrameIndex(frame);
  if (f < 0) return false;
  *out = frames[f].parent_joint < 0 ? Attachment() : JointAttachment(frames[f].parent_joint);
  out->frame = f;
  return true;
}

Eigen::Matrix4d Frame::T_parent_frame() const {
  Eigen::Matrix4d m = Eigen::Matrix4d::Identity();
  m.topLeftCorner<3, 3>() = Eigen::Quaterniond(rotation[3], rotation[0], rotation[1], rotation[2]).toRotationMatrix();
  m.topRightCorner<3, 1>() << translation[0], translation[1], translation[2];
  return m;
}

void Frame::SetTransform(const Eigen::Matrix4d& T) {
  const Eigen::Quaterniond q(Eigen::Matrix3d(T.topLeftCorner<3, 3>()));
  rotation = {q.x(), q.y(), q.z(), q.w()};
  translation = {T(0, 3), T(1, 3), T(2, 3)};
}

const char* ConventionName(Convention c) {
  switch (c) {
    case Convention::kDh:
      return "dh";
    case Convention::kModifiedDh:
      return "mdh";
    case Convention::kHayati:
      return "hayati";
    case Convention::kOrigin:
      return "origin";
  }
  return "?";
}

bool ConventionFromName(const std::string& name, Convention* c) {
  for (Convention x : {Convention::kDh, Convention::kModifiedDh, Convention::kHayati, Convention::kOrigin}) {
    if (name == ConventionName(x)) {
      *c = x;
      return true;
    }
  }
  return false;
}

const char* JointTypeName(JointType t) {
  return t == JointType::kRevolute ? "revolute" : t == JointType::kPrismatic ? "prismatic" : "fixed";
}

int Joint::Size() const {
  switch (convention) {
    case Convention::kDh:
    case Convention::kModifiedDh:
      return kDhSize;
    case Convention::kHayati:
      return kDhSize + 1;
    case Convention::kOrigin:
      return type == JointType::kFixed ? 6 : 7;
  }
  return 0;
}

const char* Joint::CoordinateName(int c) const {
  static const char* kDhNames[5] = {"a", "d", "alpha", "offset", "beta"};
  static const char* kOriginNames[7] = {"x", "y", "z", "rx", "ry", "rz", "offset"};
  return convention == Convention::kOrigin ? kOriginNames[c] : kDhNames[c];
}

bool Joint::IsLength(int c) const {
  if (convention == Convention::kOrigin) return c < 3 || (c == kOriginOffset && type == JointType::kPrismatic);
  return c == kDhA || c == kDhD;
}

int Joint::VariableCoordinate() const {
  if (type == JointType::kFixed) return -1;
  if (convention == Convention::kOrigin) return kOriginOffset;
  return type == JointType::kPrismatic ? kDhD : kDhOffset;
}

Eigen::Matrix4d Joint::OriginMatrix() const {
  return OriginChartMatrix<double>(p.data() + kOriginX, origin_rotation, p.data() + kOriginRotation);
}

void Joint::Rechart(const Eigen::Matrix3d& new_reference) {
  const Eigen::Matrix3d R = new_reference.transpose() * OriginMatrix().topLeftCorner<3, 3>();
  const Eigen::AngleAxisd aa(R);
  const Eigen::Vector3d r = aa.angle() * aa.axis();
  for (int i = 0; i < 3; ++i) p[kOriginRotation + i] = r[i];
  origin_rotation = new_reference;
}

double RobotReach(const RobotModel& model) {
  // Fixed draws: the same bound every run.
  std::mt19937_64 rng(1);
  std::vector<std::vector<double>> qs(256, std::vector<double>(model.variables.size(), 0.0));
  for (std::vector<double>& q : qs) {
    for (size_t v = 0; v < q.size(); ++v) {
      q[v] = std::uniform_real_distribution<double>(model.variables[v].lower, model.variables[v].upper)(rng);
    }
  }
  std::vector<Attachment> ends;
  for (size_t j = 0; j < model.joints.size(); ++j) ends.push_back(model.JointAttachment(static_cast<int>(j)));
  for (const Frame& f : model.frames) {
    Attachment a;
    model.FrameAttachment(f.name, &a);
    ends.push_back(a);
  }
  double reach = 0;
  for (const Attachment& end : ends) {
    const KinematicPath path(model, Attachment(), end);
    for (const std::vector<double>& q : qs) {
      reach = std::max(reach, path.Evaluate(model, q.data()).topRightCorner<3, 1>().norm());
    }
  }
  return reach;
}

void RechartOrigins(const RobotModel& reference, RobotModel* other) {
  for (size_t j = 0; j < other->joints.size() && j < reference.joints.size(); ++j) {
    Joint& o = other->joints[j];
    const Joint& r = reference.joints[j];
    if (o.convention == Convention::kOrigin && r.convention == Convention::kOrigin) o.Rechart(r.origin_rotation);
  }
}

ParameterBlock RobotModel::Block(int b) const {
  const int J = static_cast<int>(joints.size());
  if (b < J) return {ParameterBlock::kJoint, b};
  return {(b - J) % 2 == 0 ? ParameterBlock::kTranslation : ParameterBlock::kRotation, (b - J) / 2};
}

double* RobotModel::BlockData(int b) {
  const ParameterBlock k = Block(b);
  if (k.kind == ParameterBlock::kJoint) return joints[k.owner].p.data();
  return k.kind == ParameterBlock::kTranslation ? frames[k.owner].translation.data() : frames[k.owner].rotation.data();
}

const double* RobotModel::BlockData(int b) const { return const_cast<RobotModel*>(this)->BlockData(b); }

int RobotModel::BlockSize(int b) const {
  const ParameterBlock k = Block(b);
  if (k.kind == ParameterBlock::kJoint) return joints[k.owner].Size();
  return k.kind == ParameterBlock::kTranslation ? 3 : 4;
}

int RobotModel::TangentSize(int b) const {
  const ParameterBlock k = Block(b);
  return k.kind == ParameterBlock::kJoint ? joints[k.owner].Size() : 3;
}

std::string RobotModel::CoordinateName(int b, int c) const {
  static const char* kTranslationNames[3] = {"tx", "ty", "tz"};
  static const char* kRotationNames[3] = {"rx", "ry", "rz"};
  const ParameterBlock k = Block(b);
  if (k.kind == ParameterBlock::kJoint) return joints[k.owner].name + "." + joints[k.owner].CoordinateName(c);
  return frames[k.owner].name + "." +
         (k.kind == ParameterBlock::kTranslation ? kTranslationNames[c] : kRotationNames[c]);
}

ParameterValues RobotModel::Values() const {
  ParameterValues v;
  for (int b = 0; b < NumBlocks(); ++b) {
    const double* x = BlockData(b);
    v.emplace_back(x, x + BlockSize(b));
  }
  return v;
}

void RobotModel::SetValues(const ParameterValues& values) {
  for (int b = 0; b < NumBlocks(); ++b) std::copy(values[b].begin(), values[b].end(), BlockData(b));
}

namespace {

// One variable per distinct name, in order of first appearance; the joints a
// variable drives must agree on its limits.
bool DeriveVariables(RobotModel* model, std::string* error) {
  model->variables.clear();
  model->joint_variable.assign(model->joints.size(), -1);
  for (size_t j = 0; j < model->joints.size(); ++j) {
    const Joint& joint = model->joints[j];
    if (joint.convention == Convention::kOrigin && std::abs(joint.axis.norm() - 1.0) > 1e-9) {
      *error = Field("joints", j, "axis") + "joint '" + joint.name + "': the axis is not a unit vector";
      return false;
    }
    if (joint.type == JointType::kFixed) {
      if (!joint.variable.empty()) {
        *error = Field("joints", j, "variable") + "joint '" + joint.name + "' is fixed: it has no variable";
        return false;
      }
      continue;
    }
    if (joint.variable.empty()) {
      *error = Field("joints", j, "variable") + "joint '" + joint.name + "' has an empty variable name";
      return false;
    }
    if (const std::string problem = plausible::NameProblem(joint.variable); !problem.empty()) {
      *error = Field("joints", j, "variable") + "joint '" + joint.name + "': the variable name holds " + problem;
      return false;
    }
    if (joint.type == JointType::kPrismatic && joint.convention == Convention::kHayati) {
      *error = Field("joints", j, "type") + "joint '" + joint.name + "': a Hayati joint is revolute";
      return false;
    }
    if (!(joint.lower < joint.upper)) {
      *error = Field("joints", j, "limits") + "joint '" + joint.name + "': limits must satisfy lower < upper";
      return false;
    }
    int v = model->VariableIndex(joint.variable);
    if (v < 0) {
      model->variables.push_back({joint.variable, joint.lower, joint.upper});
      v = static_cast<int>(model->variables.size()) - 1;
    } else if (model->variables[v].lower != joint.lower || model->variables[v].upper != joint.upper) {
      *error = Field("joints", j, "limits") + "joint '" + joint.name +
               "': limits differ from another joint driven by variable '" + joint.variable + "'";
      return false;
    }
    model->joint_variable[j] = v;
  }
  return true;
}

// A joint may appear in several chains only with the same base and the same
// joints before it, so that its frame is one frame of the tree.
bool CheckChains(const RobotModel& model, std::string* error) {
  const std::vector<Joint>& joints = model.joints;
  const std::vector<Chain>& chains = model.chains;
  std::vector<int> first_chain(joints.size(), -1), first_pos(joints.size(), -1);
  for (size_t c = 0; c < chains.size(); ++c) {
    const Chain& chain = chains[c];
    if (chain.joints.empty()) {
      *error = Field("chains", c, "joints") + "chain '" + chain.name + "' has no joints";
      return false;
    }
    for (size_t k = 0; k < chain.joints.size(); ++k) {
      const int j = chain.joints[k];
      if (first_chain[j] < 0) {
        first_chain[j] = static_cast<int>(c);
        first_pos[j] = static_cast<int>(k);
        continue;
      }
      if (first_chain[j] == static_cast<int>(c)) {
        *error = Field("chains", c, "joints") + "joint '" + joints[j].name + "' is listed twice in chain '" +
                 chain.name + "' (positions " + std::to_string(first_pos[j]) + " and " + std::to_string(k) + ")";
        return false;
      }
      const Chain& other = chains[first_chain[j]];
      bool same = first_pos[j] == static_cast<int>(k) && other.T_root_base == chain.T_root_base;
      for (size_t i = 0; same && i < k; ++i) same = other.joints[i] == chain.joints[i];
      if (!same) {
        *error = Field("chains", c, "joints") + "joint '" + joints[j].name + "' appears in chains '" + other.name +
                 "' and '" + chain.name + "' with different links or bases before it";
        return false;
      }
    }
  }
  for (size_t j = 0; j < joints.size(); ++j) {
    if (first_chain[j] < 0) {
      *error = Field("joints", j, "name") + "joint '" + joints[j].name + "' is in no chain";
      return false;
    }
  }
  return true;
}

bool CheckFrames(const std::vector<Frame>& frames, std::string* error) {
  for (size_t i = 0; i < frames.size(); ++i) {
    const Frame& f = frames[i];
    const double norm = std::sqrt(f.rotation[0] * f.rotation[0] + f.rotation[1] * f.rotation[1] +
                                  f.rotation[2] * f.rotation[2] + f.rotation[3] * f.rotation[3]);
    if (std::abs(norm - 1.0) > 1e-9) {
      *error = Field("frames", i, "transform") + "frame '" + f.name + "': rotation is not a unit quaternion";
      return false;
    }
  }
  return true;
}

// Taxel ids are unique over the whole model, not per patch: a measurement
// names its taxel by id alone.
bool CheckSkin(const std::vector<SkinPatch>& skin, std::string* error) {
  std::set<int> taxel_ids;
  for (size_t p = 0; p < skin.size(); ++p) {
    const SkinPatch& patch = skin[p];
    for (size_t i = 0; i < patch.taxels.size(); ++i) {
      const Taxel& t = patch.taxels[i];
      const std::string where = "skin[" + std::to_string(p) + "].taxels[" + std::to_string(i) + "]";
      if (!taxel_ids.insert(t.id).second) {
        *error = where + ".id: skin patch '" + patch.name + "': taxel id " + std::to_string(t.id) +
                 " is used twice in the model";
        return false;
      }
      if (std::abs(t.normal.norm() - 1.0) > 1e-6) {
        *error = where + ".normal: skin patch '" + patch.name + "': taxel " + std::to_string(t.id) +
                 " normal is not a unit vector";
        return false;
      }
    }
  }
  return true;
}

}  // namespace

bool RobotModel::Finalize(std::string* error) {
  if (!UniqueNames(joints, "joints", "joint", error) || !UniqueNames(chains, "chains", "chain", error) ||
      !UniqueNames(frames, "frames", "frame", error) || !UniqueNames(skin, "skin", "skin patch", error)) {
    return false;
  }
  // Joints and frames name parameters alike ("<name>.rx"): one name, one of them.
  for (size_t f = 0; f < frames.size(); ++f) {
    if (JointIndex(frames[f].name) >= 0) {
      *error = Field("frames", f, "name") + "frame '" + frames[f].name +
               "' has the name of a joint: their parameters would share names";
      return false;
    }
  }
  return DeriveVariables(this, error) && CheckChains(*this, error) && CheckFrames(frames, error) &&
         CheckSkin(skin, error);
}

}  // namespace calib
