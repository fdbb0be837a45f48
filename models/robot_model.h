// What a robot is: DH joints, chains sharing a root and joints, fixed frames
// (tools, fingertips) and skin patches. Pure data plus look-ups; loading and
// saving live in datasets/io/robot_io.h, kinematics in models/kinematic_path.h.
// The model carries its nominal values; a calibration works on copies of the
// values alone (ParameterValues), never on copies of the robot.
#pragma once

#include <Eigen/Core>
#include <array>
#include <string>
#include <vector>

namespace calib {

// Order of the four DH parameters of a joint inside its parameter block.
enum DhIndex { kDhA = 0, kDhD = 1, kDhAlpha = 2, kDhOffset = 3 };
inline constexpr int kDhSize = 4;
inline constexpr const char* kDhNames[kDhSize] = {"a", "d", "alpha", "offset"};

// One standard-DH revolute link. theta = q(variable) + offset.
struct Joint {
  std::string name;                               // also the parameter-block name: "<name>.a" etc.
  std::string variable;                           // joint-angle variable (encoder) driving the link
  std::array<double, kDhSize> dh = {0, 0, 0, 0};  // a [m], d [m], alpha, offset [rad]
  double lower = 0;                               // limits of the variable [rad]
  double upper = 0;
};

// A serial chain: T_root_base, then its joints in order from the root.
struct Chain {
  std::string name;
  Eigen::Matrix4d T_root_base = Eigen::Matrix4d::Identity();
  std::vector<int> joints;  // indices into RobotModel::joints
};

// A rigid frame attached to the frame after `parent_joint` (or to the root when
// parent_joint is -1): tool points, fingertips, sensor mounts. Its pose is two
// parameter blocks, so that a job can calibrate it (camera extrinsics, an
// external sensor): a translation and a unit quaternion.
struct Frame {
  std::string name;
  int parent_joint = -1;
  std::array<double, 3> translation = {0, 0, 0};  // [m]
  std::array<double, 4> rotation = {0, 0, 0, 1};  // unit quaternion, Eigen order x, y, z, w
  Eigen::Matrix4d T_parent_frame() const;
  void SetTransform(const Eigen::Matrix4d& T_parent_frame);
};

// Values of parameter blocks, one vector per block: the model's blocks first
// (RobotModel block order), then any blocks a calibration adds.
using ParameterValues = std::vector<std::vector<double>>;

// The model's parameter blocks: one DH block per joint (blocks 0..J-1), then a
// translation and a rotation block per frame.
struct ParameterBlock {
  enum Kind { kDh, kTranslation, kRotation } kind = kDh;
  int owner = -1;  // joint or frame index
};

struct Taxel {
  int id = 0;
  Eigen::Vector3d position = Eigen::Vector3d::Zero();  // in the link frame [m]
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();   // outward unit normal
};

// Tactile elements fixed to the frame after `link` (a joint index).
struct SkinPatch {
  std::string name;
  int link = -1;
  std::vector<Taxel> taxels;
};

// A point of attachment in the kinematic tree: the frame after the first
// `num_links` joints of `chain` (chain -1: the root), then optionally a
// frame (index into RobotModel::frames) attached there.
struct Attachment {
  int chain = -1;
  int num_links = 0;
  int frame = -1;
};

struct Variable {
  std::string name;
  double lower = 0;
  double upper = 0;
};

struct RobotModel {
  std::string name;
  std::string description;
  std::vector<Joint> joints;
  std::vector<Chain> chains;
  std::vector<Frame> frames;
  std::vector<SkinPatch> skin;
  // Derived by Finalize(): one entry per distinct joint variable, in order of
  // first appearance, and each joint's index into it.
  std::vector<Variable> variables;
  std::vector<int> joint_variable;

  // Recomputes the derived members and checks the model's consistency (unique
  // names, chains that share a joint share everything before it, limits of
  // joints driven by one variable agree). Returns false with a message.
  bool Finalize(std::string* error);

  int JointIndex(const std::string& name) const;
  int ChainIndex(const std::string& name) const;
  int FrameIndex(const std::string& name) const;
  int VariableIndex(const std::string& name) const;
  int PatchIndex(const std::string& name) const;
  // The patch and taxel with this id, or false.
  bool FindTaxel(int id, int* patch, int* taxel) const;

  // Where a joint's frame, a named frame or the root sits in the tree.
  Attachment JointAttachment(int joint) const;
  bool FrameAttachment(const std::string& frame, Attachment* out) const;

  int NumBlocks() const { return static_cast<int>(joints.size() + 2 * frames.size()); }
  ParameterBlock Block(int b) const;
  int JointBlock(int joint) const { return joint; }
  int TranslationBlock(int frame) const { return static_cast<int>(joints.size()) + 2 * frame; }
  int RotationBlock(int frame) const { return TranslationBlock(frame) + 1; }
  double* BlockData(int b);
  const double* BlockData(int b) const;
  int BlockSize(int b) const;    // ambient
  int TangentSize(int b) const;  // 3 for rotations
  // Name of tangent coordinate c of block b: "<joint>.a", "<frame>.tx", "<frame>.rx".
  std::string CoordinateName(int b, int c) const;
  // The values of the model's blocks, and a copy of the model carrying `values`
  // (only the first NumBlocks() entries are read).
  ParameterValues Values() const;
  void SetValues(const ParameterValues& values);
};

}  // namespace calib
