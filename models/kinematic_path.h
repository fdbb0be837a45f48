// A kinematic path between two attachments of the tree: the seed's "single
// floating-base chain" (seed 000, II.B.2). From frame A to frame B it runs the
// links of A's chain backwards (reversed DH, the rDH matrix of eq. 1) down to
// the last link A and B share, then B's chain forwards. Links shared by both
// sides cancel exactly and are left out, as in the seed. A forward chain is the
// special case A = root. Frames at either end enter through their translation
// and rotation blocks, so that their poses can be calibrated.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <memory>
#include <string>
#include <type_traits>
#include <vector>

#include "models/robot_model.h"
#include "models/transform.h"

namespace calib {

struct PathStep {
  enum Kind { kFixed, kLink, kFrame } kind = kFixed;
  int block = -1;                           // kLink: joint block; kFrame: translation block (rotation is block + 1)
  int variable = -1;                        // kLink: index into RobotModel::variables (-1: a fixed joint)
  int local_variable = -1;                  // kLink: index into Variables() (-1: a fixed joint)
  bool reversed = false;                    // kLink: inverse link (rDH for DH); kFrame: inverse transform
  Convention convention = Convention::kDh;  // kLink
  JointType type = JointType::kRevolute;    // kLink
  Eigen::Vector3d axis = Eigen::Vector3d::UnitZ();      // kLink, kOrigin
  Eigen::Matrix3d origin_rotation = Eigen::Matrix3d::Identity();  // kLink, kOrigin: R0
  Eigen::Matrix4d fixed = Eigen::Matrix4d::Identity();  // kFixed
};

// Calls f(std::integral_constant<int, N>()) with N the size of a step's block
// (`block_sizes()`), so fixed-size jets can be made for it: 4 to 6 values for
// a link, 7 for a frame's translation and quaternion (and anything larger).
template <typename F>
void WithStepBlockSize(int size, F&& f) {
  switch (size) {
    case 4:
      return f(std::integral_constant<int, 4>());
    case 5:
      return f(std::integral_constant<int, 5>());
    case 6:
      return f(std::integral_constant<int, 6>());
    default:
      return f(std::integral_constant<int, 7>());
  }
}

class KinematicPath {
 public:
  KinematicPath() = default;
  // T_from_to as a product of steps.
  KinematicPath(const RobotModel& model, const Attachment& from, const Attachment& to);

  // Model parameter blocks the path reads, in the order Evaluate expects them.
  const std::vector<int>& blocks() const { return blocks_; }
  const std::vector<int>& block_sizes() const { return block_sizes_; }
  const std::vector<PathStep>& steps() const { return steps_; }
  // Variables driving at least one link of the path, in order of first use.
  const std::vector<int>& Variables() const { return variables_; }
  // The path's variables picked out of all model variables `q`.
  std::vector<double> LocalAngles(const std::vector<double>& q) const;

  // T_from_to. values[k] points at the data of blocks()[k]; q holds all model
  // variables (RobotModel::variables order).
  template <typename T>
  Matrix4<T> Evaluate(T const* const* values, const T* q) const {
    return EvaluateSteps<T>(values, q, false);
  }
  // The same with only the path's own variables, q_local[i] = q[Variables()[i]]:
  // what a residual stores and converts to the scalar type.
  template <typename T>
  Matrix4<T> EvaluateLocal(T const* const* values, const T* q_local) const {
    return EvaluateSteps<T>(values, q_local, true);
  }

  // The transform of step `s` alone: values as for Evaluate, q the path's
  // own variables (local) or all model variables.
  template <typename T>
  Matrix4<T> StepTransform(const PathStep& s, T const* const* values, const T* q, bool local) const {
    if (s.kind == PathStep::kFixed) return s.fixed.template cast<T>();
    if (s.kind == PathStep::kLink) {
      const int v = local ? s.local_variable : s.variable;
      return LinkTransform<T>(s, values[local_[s.block]], v < 0 ? T(0) : q[v]);
    }
    return FrameTransform<T>(s, values[local_[s.block]], values[local_[s.block + 1]]);
  }
  // A link step with its block `p` and joint variable `q` (ignored for a
  // fixed joint).
  template <typename T>
  static Matrix4<T> LinkTransform(const PathStep& s, const T* p, const T& q) {
    const bool prismatic = s.type == JointType::kPrismatic, fixed = s.type == JointType::kFixed;
    Matrix4<T> m;
    if (s.convention == Convention::kOrigin) {
      m = OriginChartMatrix<T>(p + kOriginX, s.origin_rotation, p + kOriginRotation);
      if (!fixed) {
        const T x = q + p[kOriginOffset];
        if (prismatic) {
          Matrix4<T> slide = Matrix4<T>::Identity();
          for (int i = 0; i < 3; ++i) slide(i, 3) = x * s.axis[i];
          m = m * slide;
        } else {
          m = m * AxisRotation<T>(s.axis, x);
        }
      }
    } else {
      const T theta = prismatic ? p[kDhOffset] : q + p[kDhOffset];
      const T d = prismatic ? p[kDhD] + q : p[kDhD];
      if (s.convention == Convention::kDh) {
        if (s.reversed) return ReversedDhMatrix<T>(-p[kDhA], -d, -p[kDhAlpha], -theta);
        return DhMatrix<T>(p[kDhA], d, p[kDhAlpha], theta);
      }
      m = s.convention == Convention::kModifiedDh ? ModifiedDhMatrix<T>(p[kDhA], d, p[kDhAlpha], theta)
                                                  : HayatiMatrix<T>(p[kDhA], d, p[kDhAlpha], theta, p[kDhBeta]);
    }
    return s.reversed ? RigidInverse<T>(m) : m;
  }
  // A revolute standard-DH link from the sines and cosines of theta = q +
  // offset and of alpha (only a and d are read from `p`).
  template <typename T>
  static Matrix4<T> LinkTransformTrig(
      const PathStep& s, const T* p, const T& st, const T& ct, const T& sa, const T& ca) {
    if (s.reversed) return DhMatrixTrig<DhForm::kModified, T>(-p[kDhA], -p[kDhD], -st, ct, -sa, ca);  // rDH
    return DhMatrixTrig<DhForm::kStandard, T>(p[kDhA], p[kDhD], st, ct, sa, ca);
  }
  // A frame step with its translation `t` and unit quaternion `r` (x, y, z, w).
  template <typename T>
  static Matrix4<T> FrameTransform(const PathStep& s, const T* t, const T* r) {
    Matrix4<T> f = Matrix4<T>::Identity();
    f.template topLeftCorner<3, 3>() = Eigen::Quaternion<T>(r[3], r[0], r[1], r[2]).toRotationMatrix();
    f.template topRightCorner<3, 1>() << t[0], t[1], t[2];
    return s.reversed ? RigidInverse<T>(f) : f;
  }
  // Position of model block `block` in blocks(), or -1.
  int LocalBlock(int block) const { return block < static_cast<int>(local_.size()) ? local_[block] : -1; }
  // The model frames at the path's ends (a sensor, a measured point), -1
  // where an end is the root or a joint's frame.
  int from_frame() const { return from_frame_; }
  int to_frame() const { return to_frame_; }

 private:
  template <typename T>
  Matrix4<T> EvaluateSteps(T const* const* values, const T* q, bool local) const {
    Matrix4<T> m = Matrix4<T>::Identity();
    for (const PathStep& s : steps_) m = m * StepTransform<T>(s, values, q, local);
    return m;
  }

 public:
  // T_from_to with the DH and frame values held constant (copied in as
  // `values`, one vector per block) and the joint angles `moving` (of type T)
  // written over `q_base` at `variables`: what inverse kinematics solves over.
  template <typename T>
  Matrix4<T> EvaluateAtAngles(const std::vector<std::vector<double>>& values,
                              const std::vector<double>& q_base,
                              const std::vector<int>& variables,
                              const T* moving) const {
    std::vector<T> q(q_base.size());
    for (size_t i = 0; i < q_base.size(); ++i) q[i] = T(q_base[i]);
    for (size_t k = 0; k < variables.size(); ++k) q[variables[k]] = moving[k];
    std::vector<std::vector<T>> typed(values.size());
    std::vector<const T*> blocks(values.size());
    for (size_t b = 0; b < values.size(); ++b) {
      for (double v : values[b]) typed[b].push_back(T(v));
      blocks[b] = typed[b].data();
    }
    return Evaluate<T>(blocks.data(), q.data());
  }
  // The values of this path's blocks in `model`, for EvaluateAtAngles.
  std::vector<std::vector<double>> BlockValues(const RobotModel& model) const;

  // Convenience for double evaluation straight from a model's values, or from
  // block values (model block order; only the path's blocks are read).
  Eigen::Matrix4d Evaluate(const RobotModel& model, const double* q) const;
  Eigen::Matrix4d Evaluate(const ParameterValues& values, const double* q) const;

 private:
  std::vector<int> blocks_, block_sizes_;
  std::vector<int> variables_;
  std::vector<int> local_;  // model block -> position in blocks_ (or -1)
  std::vector<PathStep> steps_;
  int from_frame_ = -1, to_frame_ = -1;
  void AddFixed(const Eigen::Matrix4d& m);
  void AddLink(const RobotModel& model, int joint, bool reversed);
  void AddFrame(const RobotModel& model, int frame, bool inverse);
  void UseBlock(const RobotModel& model, int block);
};

// T_from_to between two frames ("root" is the root); throws InputError naming
// a frame the model does not have.
std::shared_ptr<const KinematicPath> FramePath(const RobotModel& model, const std::string& from, const std::string& to);

}  // namespace calib
