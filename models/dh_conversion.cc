#include "models/dh_conversion.h"

#include <Eigen/Geometry>
#include <Eigen/QR>
#include <algorithm>
#include <cmath>
#include <cstdio>

#include "models/kinematic_path.h"
#include "models/transform.h"

namespace calib {
namespace {

struct Line {
  Eigen::Vector3d point;  // the point of the axis closest to the root's origin
  Eigen::Vector3d direction;
};

Eigen::Matrix4d FrameAfterJoint(const RobotModel& m, int joint, const std::vector<double>& q) {
  return KinematicPath(m, Attachment(), m.JointAttachment(joint)).Evaluate(m, q.data());
}

Eigen::Matrix4d FramePose(const RobotModel& m, int frame, const std::vector<double>& q) {
  Attachment a;
  m.FrameAttachment(m.frames[frame].name, &a);
  return KinematicPath(m, Attachment(), a).Evaluate(m, q.data());
}

// The axis of revolute joint `joint` at `q`: the rigid motion of its frame
// when its variable turns by a third of a turn is a rotation about that line
// (exact, for any convention).
bool AxisOf(const RobotModel& m, int joint, const std::vector<double>& q, Line* line) {
  constexpr double kTurn = M_PI / 3;
  std::vector<double> turned = q;
  turned[m.joint_variable[joint]] += kTurn;
  const Eigen::Matrix4d M = FrameAfterJoint(m, joint, turned) * RigidInverse(FrameAfterJoint(m, joint, q));
  const Eigen::Matrix3d R = M.topLeftCorner<3, 3>();
  const Eigen::AngleAxisd aa(R);
  if (!(std::abs(aa.angle() - kTurn) < 1e-9)) return false;
  line->direction = aa.axis().normalized();
  const Eigen::Matrix3d A = Eigen::Matrix3d::Identity() - R;
  line->point = A.completeOrthogonalDecomposition().solve(M.topRightCorner<3, 1>());
  return true;
}

Eigen::Matrix4d FrameOf(const Eigen::Vector3d& x, const Eigen::Vector3d& z, const Eigen::Vector3d& o) {
  Eigen::Matrix4d T = Eigen::Matrix4d::Identity();
  T.block<3, 1>(0, 0) = x;
  T.block<3, 1>(0, 1) = z.cross(x);
  T.block<3, 1>(0, 2) = z;
  T.block<3, 1>(0, 3) = o;
  return T;
}

double SignedAngle(const Eigen::Vector3d& from, const Eigen::Vector3d& to, const Eigen::Vector3d& about) {
  return std::atan2(from.cross(to).dot(about), from.dot(to));
}

// Configurations of `m` by the names of `from`'s variables.
std::vector<double> Renamed(const RobotModel& from, const std::vector<double>& q, const RobotModel& m) {
  std::vector<double> out(m.variables.size(), 0.0);
  for (size_t v = 0; v < from.variables.size(); ++v) {
    const int k = m.VariableIndex(from.variables[v].name);
    if (k >= 0) out[k] = q[v];
  }
  return out;
}

}  // namespace

DhConversion ConvertToDh(const RobotModel& model, double parallel_angle_rad) {
  DhConversion out;
  if (model.chains.size() != 1) {
    out.reason =
        "the model has " + std::to_string(model.chains.size()) + " chains (a DH table is for one serial chain)";
    return out;
  }
  if (!model.skin.empty()) {
    out.reason = "the model carries skin patches";
    return out;
  }
  const Chain& chain = model.chains[0];
  std::vector<int> movable;
  std::vector<int> movable_before(model.joints.size(), 0);  // movable joints up to and including each joint
  for (int j : chain.joints) {
    const Joint& joint = model.joints[j];
    if (joint.type == JointType::kPrismatic) {
      out.reason = "joint '" + joint.name + "' is prismatic (the table converts revolute joints)";
      return out;
    }
    if (joint.type == JointType::kRevolute) {
      for (int other : movable) {
        if (model.joint_variable[other] == model.joint_variable[j]) {
          out.reason = "joints '" + model.joints[other].name + "' and '" + joint.name + "' share a variable";
          return out;
        }
      }
      movable.push_back(j);
    }
    movable_before[j] = static_cast<int>(movable.size());
  }
  if (movable.empty()) {
    out.reason = "the chain has no revolute joint";
    return out;
  }
  if (chain.joints.size() != model.joints.size()) {
    out.reason = "some joints are in no chain";
    return out;
  }
  const std::vector<double> q0(model.variables.size(), 0.0);
  std::vector<Line> axes(movable.size());
  for (size_t k = 0; k < movable.size(); ++k) {
    if (!AxisOf(model, movable[k], q0, &axes[k])) {
      out.reason = "the axis of joint '" + model.joints[movable[k]].name + "' could not be found";
      return out;
    }
  }
  const int n = static_cast<int>(movable.size());

  // The first tool frame (attached after the last revolute joint) sets d_n.
  int tool = -1;
  for (size_t f = 0; f < model.frames.size() && tool < 0; ++f) {
    const int parent = model.frames[f].parent_joint;
    if (parent >= 0 && movable_before[parent] == n) tool = static_cast<int>(f);
  }

  // Frame 0 on the first axis, at the foot of the root's origin, x the root's x
  // (or y) made perpendicular to the axis.
  std::vector<Eigen::Matrix4d> frames(n + 1);
  Eigen::Vector3d z = axes[0].direction, o = axes[0].point;
  Eigen::Vector3d x = Eigen::Vector3d::UnitX() - z.x() * z;
  if (x.norm() < 1e-6) x = Eigen::Vector3d::UnitY() - z.y() * z;
  x.normalize();
  frames[0] = FrameOf(x, z, o);
  RobotModel& dh = out.model;
  dh.name = model.name;
  dh.description = "Standard DH of " + model.name +
                   " (converted from its joint axes; base transform and tool frames "
                   "carry the rest). " +
                   model.description;
  for (int i = 0; i < n; ++i) {
    Eigen::Vector3d c_i, x_next, z_next, o_next;
    if (i + 1 < n) {
      const Line& next = axes[i + 1];
      const Eigen::Vector3d u = next.direction;
      const Eigen::Vector3d w = z.cross(u);
      const double b = z.dot(u);
      const Eigen::Vector3d r = o - next.point;
      Eigen::Vector3d c_next;
      if (w.norm() < 1e-12) {  // parallel: d = 0 on this axis
        c_i = o;
        c_next = next.point + (o - next.point).dot(u) * u;
      } else {
        // The feet of the common normal, with |w|^2 for 1 - b^2 and the
        // numerators b e - d1 = -(u x w).r, e - b d1 = (w x z).r (e = u.r,
        // d1 = z.r): free of the cancellation that nearly parallel axes
        // (b -> 1) would put into the far-off feet.
        const double denom = w.squaredNorm();
        c_i = o - (u.cross(w).dot(r) / denom) * z;
        c_next = next.point + (w.cross(z).dot(r) / denom) * u;
      }
      // x along the common normal: z x u where the axes are not parallel (a
      // then signed, so that axes that nearly meet keep the x of axes that
      // meet), else towards the next axis (or the previous x on the same line).
      const Eigen::Vector3d between = c_next - c_i;
      if (w.norm() >= 1e-12) {
        x_next = w.normalized();
      } else if (between.norm() > 1e-12) {
        x_next = between.normalized();
      } else {
        x_next = x;
      }
      z_next = u;
      o_next = c_next;
      const double angle = std::atan2(w.norm(), std::abs(b));
      const double far = std::abs((c_i - o).dot(z));
      if (angle < parallel_angle_rad && far > 0.01) {
        out.near_parallel.push_back({model.joints[movable[i]].name, model.joints[movable[i + 1]].name, angle, far});
      }
    } else {
      // The last frame on the last axis, level with the tool frame.
      const double d_n = tool >= 0 ? (FramePose(model, tool, q0).topRightCorner<3, 1>() - o).dot(z) : 0.0;
      c_i = o + d_n * z;
      x_next = x;
      z_next = z;
      o_next = c_i;
    }
    Joint j;
    const Joint& original = model.joints[movable[i]];
    j.name = original.name;
    j.variable = original.variable;
    j.convention = Convention::kDh;
    j.type = JointType::kRevolute;
    j.lower = original.lower;
    j.upper = original.upper;
    j.p[kDhA] = (o_next - c_i).dot(x_next);
    j.p[kDhD] = (c_i - o).dot(z);
    j.p[kDhAlpha] = SignedAngle(z, z_next, x_next);
    j.p[kDhOffset] = SignedAngle(x, x_next, z);
    dh.joints.push_back(j);
    x = x_next;
    z = z_next;
    o = o_next;
    frames[i + 1] = FrameOf(x, z, o);
  }
  Chain c;
  c.name = chain.name;
  c.T_root_base = frames[0];
  for (int i = 0; i < n; ++i) c.joints.push_back(i);
  dh.chains.push_back(c);
  for (size_t f = 0; f < model.frames.size(); ++f) {
    Frame frame = model.frames[f];
    const int parent = frame.parent_joint;
    const int k = parent < 0 ? 0 : movable_before[parent];
    frame.parent_joint = k == 0 ? -1 : k - 1;
    frame.SetTransform(RigidInverse(k == 0 ? Eigen::Matrix4d::Identity() : frames[k]) *
                       FramePose(model, static_cast<int>(f), q0));
    dh.frames.push_back(frame);
  }
  std::string error;
  if (!dh.Finalize(&error)) {
    out.reason = "the converted model is inconsistent: " + error;
    return out;
  }

  // The check: every frame where the model has it, every axis on its line,
  // at configurations spread over the limits (fixed fractions: the same every run).
  for (double fraction : {0.5, 0.13, 0.87, 0.31, 0.69, 0.0}) {
    std::vector<double> q(model.variables.size());
    for (size_t v = 0; v < q.size(); ++v) {
      const Variable& range = model.variables[v];
      q[v] = fraction == 0.0 ? 0.0 : range.lower + fraction * (range.upper - range.lower);
    }
    const std::vector<double> q_dh = Renamed(model, q, dh);
    for (size_t f = 0; f < model.frames.size(); ++f) {
      const double e =
          (FramePose(model, static_cast<int>(f), q) - FramePose(dh, static_cast<int>(f), q_dh)).cwiseAbs().maxCoeff();
      out.check_error = std::max(out.check_error, e);
    }
    for (int i = 0; i < n; ++i) {
      Line a, b;
      if (!AxisOf(model, movable[i], q, &a) || !AxisOf(dh, i, q_dh, &b)) {
        out.check_error = std::max(out.check_error, 1.0);
        continue;
      }
      const Eigen::Vector3d off = b.point - a.point;
      out.check_error = std::max(out.check_error, (a.direction - b.direction).cwiseAbs().maxCoeff());
      out.check_error = std::max(out.check_error, (off - off.dot(a.direction) * a.direction).norm());
    }
  }
  // Far-off common normals carry their cancelling d values' rounding (about
  // eps d / angle); beyond a micrometre the table is refused, not trusted.
  double tolerance = 1e-9;
  for (const NearParallelAxes& p : out.near_parallel) {
    tolerance = std::max(tolerance, 1e-13 * p.distance_m / p.angle_rad);
  }
  if (tolerance > 1e-6) {
    out.reason =
        "consecutive axes so nearly parallel that standard DH needs common normals too far off to be "
        "checked to 1 um (use the model's own convention or Hayati's beta)";
    return out;
  }
  if (!(out.check_error <= tolerance)) {
    char line[160];
    std::snprintf(line, sizeof line, "the converted model is %.3g off the original (check)", out.check_error);
    out.reason = line;
    return out;
  }
  out.ok = true;
  return out;
}

}  // namespace calib
