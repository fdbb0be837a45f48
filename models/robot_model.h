// What a robot is: joints (DH, modified DH, Hayati or URDF origins), chains sharing a root and joints, fixed frames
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

// How a joint's parameter block describes its link, and what moves it.
//   kDh        standard (distal) DH: A = Rz(theta) Tz(d) Tx(a) Rx(alpha)
//   kModifiedDh Craig's modified DH: A = Rx(alpha) Tx(a) Rz(theta) Tz(d), with
//              a and alpha those of the link before the joint
//   kHayati    DH with Hayati's beta: A = Rz(theta) Tz(d) Tx(a) Rx(alpha) Ry(beta),
//              well-conditioned where consecutive axes are (nearly) parallel:
//              there d is left fixed and beta takes the axis' tilt that DH
//              could only express through a far-off common normal
//   kOrigin    a URDF joint: A = T(xyz) R0 Exp(r) M(axis, q + offset), R0 the
//              origin's rotation as the robot file gives it (URDF rpy: Rz(yaw)
//              Ry(pitch) Rx(roll)), r a rotation vector about the joint frame's
//              own axes that the calibration moves, M a rotation about or a
//              translation along the unit axis. The chart r is never singular
//              (roll, pitch, yaw lose a direction at pitch = +-90 degrees, as
//              in the ROS UR descriptions); over-complete (6 + 1 values), the
//              identifiability analysis picks the base set
// Revolute joints turn theta (or the axis) by q + offset; prismatic ones slide
// d (or along the axis) by q + offset; fixed ones have no variable.
enum class Convention { kDh, kModifiedDh, kHayati, kOrigin };
enum class JointType { kRevolute, kPrismatic, kFixed };

// Block layout of the DH family (kDh, kModifiedDh, kHayati); kHayati adds beta.
enum DhIndex { kDhA = 0, kDhD = 1, kDhAlpha = 2, kDhOffset = 3, kDhBeta = 4 };
inline constexpr int kDhSize = 4;
// Block layout of kOrigin: translation, rotation vector, offset.
enum OriginIndex { kOriginX = 0, kOriginRotation = 3, kOriginOffset = 6 };
inline constexpr int kMaxJointSize = 7;

const char* ConventionName(Convention c);  // "dh", "mdh", "hayati", "origin"
bool ConventionFromName(const std::string& name, Convention* c);
const char* JointTypeName(JointType t);  // "revolute", "prismatic", "fixed"

// One link and the joint that moves it.
struct Joint {
  std::string name;      // also the parameter-block name: "<name>.a" etc.
  std::string link;      // the link its frame is (a URDF's child link); may be empty
  std::string variable;  // joint variable (encoder) driving it; empty for a fixed joint
  Convention convention = Convention::kDh;
  JointType type = JointType::kRevolute;
  // The parameter block, Size() values: [a, d, alpha, offset (, beta)] [m, rad]
  // for the DH family, [x, y, z, rx, ry, rz (, offset)] for kOrigin.
  std::array<double, kMaxJointSize> p = {0, 0, 0, 0, 0, 0, 0};
  Eigen::Vector3d axis = Eigen::Vector3d::UnitZ();  // kOrigin: unit axis in the joint frame
  // kOrigin: R0, the structure's reference rotation of the origin; the
  // origin's rotation is R0 Exp(p[3..5]).
  Eigen::Matrix3d origin_rotation = Eigen::Matrix3d::Identity();
  double lower = 0;                                 // limits of the variable [rad or m]
  double upper = 0;

  int Size() const;
  const char* CoordinateName(int c) const;
  bool IsLength(int c) const;
  // The coordinate the variable adds to (the derivative by q is the
  // derivative by it), or -1 for a fixed joint.
  int VariableCoordinate() const;
  // kOrigin: the origin's transform T(xyz) R0 Exp(r), without the joint's motion.
  Eigen::Matrix4d OriginMatrix() const;
  // kOrigin: a new reference rotation R0' with the same origin: r becomes
  // Log(R0'^T R0 Exp(r)) (the short way, |r| <= pi).
  void Rechart(const Eigen::Matrix3d& new_reference);
};


// Adds draw(length) to each length of the joint's block and draw(angle) to
// each angle, in block order: how the simulators make a true robot.
template <typename Draw>
void PerturbJoint(double length, double angle, Draw&& draw, Joint* j) {
  for (int c = 0; c < j->Size(); ++c) j->p[c] += draw(j->IsLength(c) ? length : angle);
}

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

// The model's parameter blocks: one block per joint (blocks 0..J-1), then a
// translation and a rotation block per frame.
struct ParameterBlock {
  enum Kind { kJoint, kTranslation, kRotation } kind = kJoint;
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

// How far the robot reaches from the root [m]: the largest distance of any
// joint's frame or frame from the root over 256 configurations drawn within
// the limits (fixed draws: the same every run).
double RobotReach(const RobotModel& model);

// `other` (a model of the same joints: a simulated truth, a calibrated
// model) with each URDF-origin joint's rotation re-expressed in the chart of
// the same joint of `reference`, so that their values compare coordinate by
// coordinate. The kinematics are unchanged.
void RechartOrigins(const RobotModel& reference, RobotModel* other);

}  // namespace calib
