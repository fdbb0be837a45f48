// A kinematic path between two attachments of the tree: the seed's "single
// floating-base chain" (seed 000, II.B.2). From frame A to frame B it runs the
// links of A's chain backwards (reversed DH, the rDH matrix of eq. 1) down to
// the last link A and B share, then B's chain forwards. Links shared by both
// sides cancel exactly and are left out, as in the seed. A forward chain is the
// special case A = root.
#pragma once

#include <vector>

#include <Eigen/Core>

#include "models/robot_model.h"
#include "models/transform.h"

namespace calib {

struct PathStep {
  bool is_link = false;
  // Link steps.
  int block = -1;     // index into KinematicPath::joints (the parameter blocks)
  int variable = -1;  // index into RobotModel::variables
  bool reversed = false;
  // Fixed steps.
  Eigen::Matrix4d fixed = Eigen::Matrix4d::Identity();
};

class KinematicPath {
 public:
  KinematicPath() = default;
  // T_from_to as a product of steps.
  KinematicPath(const RobotModel& model, const Attachment& from, const Attachment& to);

  // Model joint indices whose DH blocks the path reads, in block order.
  const std::vector<int>& joints() const { return joints_; }
  const std::vector<PathStep>& steps() const { return steps_; }
  // Variables driving at least one link of the path.
  std::vector<int> Variables() const;

  // T_from_to. blocks[b] points at the 4 DH values of joints()[b]; q holds all
  // model variables (RobotModel::variables order).
  template <typename T>
  Matrix4<T> Evaluate(T const* const* blocks, const T* q) const {
    Matrix4<T> m = Matrix4<T>::Identity();
    for (const PathStep& s : steps_) {
      if (!s.is_link) {
        m = m * s.fixed.template cast<T>();
        continue;
      }
      const T* p = blocks[s.block];
      const T theta = q[s.variable] + p[kDhOffset];
      if (s.reversed) {
        m = m * ReversedDhMatrix<T>(-p[kDhA], -p[kDhD], -p[kDhAlpha], -theta);
      } else {
        m = m * DhMatrix<T>(p[kDhA], p[kDhD], p[kDhAlpha], theta);
      }
    }
    return m;
  }

  // Convenience for double evaluation straight from a model's joint values.
  Eigen::Matrix4d Evaluate(const RobotModel& model, const double* q) const;

 private:
  std::vector<int> joints_;
  std::vector<PathStep> steps_;
  void AddFixed(const Eigen::Matrix4d& m);
  void AddLink(const RobotModel& model, int joint, bool reversed);
};

}  // namespace calib
