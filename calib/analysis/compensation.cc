#include "calib/analysis/compensation.h"

#include <Eigen/Geometry>
#include <Eigen/SVD>
#include <algorithm>
#include <cmath>

#include "datasets/io/csv.h"
#include "datasets/io/sample_io.h"
#include "datasets/simulators/inverse_kinematics.h"
#include "models/base/errors.h"
#include "models/base/plausible.h"
#include "models/kinematic_path.h"

namespace calib {
namespace {

// The two models must be the same robot: joints, variables and frame.
void CheckSameRobot(const RobotModel& nominal, const RobotModel& calibrated, const std::string& frame) {
  bool same =
      nominal.variables.size() == calibrated.variables.size() && nominal.joints.size() == calibrated.joints.size();
  for (size_t v = 0; same && v < nominal.variables.size(); ++v) {
    same = nominal.variables[v].name == calibrated.variables[v].name;
  }
  if (!same) {
    throw InputError("correct: the calibrated robot '" + calibrated.name +
                     "' does not have the joints of the nominal '" + nominal.name + "'");
  }
  Attachment a;
  for (const RobotModel* m : {&nominal, &calibrated}) {
    if (!m->FrameAttachment(frame, &a)) {
      throw InputError("correct: --frame: robot '" + m->name + "' has no frame '" + frame + "'");
    }
  }
}

// sigma_min / sigma_max of the pose Jacobian by the path's variables at `q`
// (central differences; orientation rows times `length` [m]; the position
// rows alone for a position target).
double Conditioning(const RobotModel& m,
                    const KinematicPath& path,
                    const std::vector<int>& vars,
                    const std::vector<double>& q,
                    double length,
                    bool position_only) {
  constexpr double kStep = 1e-6;
  Eigen::MatrixXd J(6, vars.size());
  std::vector<double> a = q, b = q;
  for (size_t k = 0; k < vars.size(); ++k) {
    a[vars[k]] = q[vars[k]] + kStep;
    b[vars[k]] = q[vars[k]] - kStep;
    const Eigen::Matrix4d Ta = path.Evaluate(m, a.data()), Tb = path.Evaluate(m, b.data());
    J.block<3, 1>(0, k) = (Ta.topRightCorner<3, 1>() - Tb.topRightCorner<3, 1>()) / (2 * kStep);
    const Eigen::AngleAxisd turn(Eigen::Matrix3d(Ta.topLeftCorner<3, 3>() * Tb.topLeftCorner<3, 3>().transpose()));
    J.block<3, 1>(3, k) = length * turn.angle() * turn.axis() / (2 * kStep);
    a[vars[k]] = b[vars[k]] = q[vars[k]];
  }
  const Eigen::VectorXd s =
      Eigen::JacobiSVD<Eigen::MatrixXd>(position_only ? Eigen::MatrixXd(J.topRows(3)) : J).singularValues();
  return s.size() > 0 && s[0] > 0 ? s[s.size() - 1] / s[0] : 0.0;
}

}  // namespace

CompensationSummary CompensateTargets(const RobotModel& nominal,
                                      const RobotModel& calibrated,
                                      const std::string& frame,
                                      const std::filesystem::path& targets,
                                      const std::filesystem::path& out,
                                      const CompensationLimits& limits) {
  CheckSameRobot(nominal, calibrated, frame);
  const double length = std::max(RobotReach(nominal), 0.1);
  // Each model through its own structure (conventions, axes, chain bases may
  // differ: a URDF nominal and the run's robot_dh.json), over the same joints.
  Attachment tip, calibrated_tip;
  nominal.FrameAttachment(frame, &tip);
  calibrated.FrameAttachment(frame, &calibrated_tip);
  const KinematicPath path(nominal, Attachment(), tip);
  const KinematicPath calibrated_path(calibrated, Attachment(), calibrated_tip);
  const std::vector<int>& vars = path.Variables();
  if (vars.empty()) {
    throw InputError("correct: --frame: no joint moves frame '" + frame + "' of robot '" + nominal.name +
                     "': there is nothing to compensate (name the tool or flange)");
  }
  if (calibrated_path.Variables() != vars) {
    throw InputError("correct: --frame: the calibrated robot '" + calibrated.name + "' moves frame '" + frame +
                     "' with other joints than the nominal '" + nominal.name + "'");
  }
  const CsvTable table = ReadCsv(targets);
  if (table.rows.empty()) throw InputError(table.file + ": no targets");
  const bool positions = table.Column("x") >= 0 || table.Column("y") >= 0 || table.Column("z") >= 0;
  std::string missing;
  for (int v : vars) {
    if (table.Column(nominal.variables[v].name) < 0) missing += (missing.empty() ? "'" : ", '") + nominal.variables[v].name + "'";
  }
  const bool joints = missing.empty();
  if (!positions && !joints) {
    throw InputError(table.file + ": missing joint column(s) " + missing + ": expected the joint columns of the path to '" +
                     frame + "' (targets taught with the nominal model) or x, y, z (wanted positions, root frame)");
  }
  std::vector<std::string> data;
  if (positions) {
    for (const char* c : {"x", "y", "z"}) {
      if (table.Column(c) < 0) throw InputError(table.file + ": missing column '" + std::string(c) + "'");
      data.push_back(c);
    }
  }
  const JointRows rows = ReadJointRows(table, nominal, joints ? vars : std::vector<int>{}, data);
  IkOptions ik;
  ik.limit_margin_rad = 0;
  std::vector<std::string> header = table.header;
  for (int v : vars) header.push_back(nominal.variables[v].name + "_compensated");
  for (const char* c : {"uncompensated_error_m", "residual_m"}) header.push_back(c);
  if (!positions) header.push_back("orientation_residual_rad");
  for (const char* c : {"ok", "max_change_rad", "conditioning", "flag"}) header.push_back(c);
  std::vector<std::vector<std::string>> lines;
  CompensationSummary summary;
  double uncompensated_sum = 0;
  int uncompensated_count = 0;
  for (size_t r = 0; r < table.rows.size(); ++r) {
    std::vector<double> start = rows.q[r];
    if (!joints) {
      for (int v : vars) start[v] = 0.5 * (nominal.variables[v].lower + nominal.variables[v].upper);
    }
    const Eigen::Matrix4d wanted_nominal = path.Evaluate(nominal, start.data());
    Eigen::Vector3d position = wanted_nominal.topRightCorner<3, 1>();
    if (positions) {
      for (int i = 0; i < 3; ++i) position[i] = table.NumberIn(r, table.Column(data[i]), -plausible::kLength_m, plausible::kLength_m, "m");
    }
    IkResult result =
        positions
            ? SolvePosition(calibrated, calibrated_path, position, start, vars, ik)
            : SolvePose(calibrated, calibrated_path, position, wanted_nominal.topLeftCorner<3, 3>(), start, vars, ik);
    bool inside = true;
    for (int v : vars) {
      inside = inside && result.q[v] >= calibrated.variables[v].lower - 1e-12 &&
               result.q[v] <= calibrated.variables[v].upper + 1e-12;
    }
    const bool ok = result.success && inside;
    std::vector<std::string> line = table.rows[r];
    for (int v : vars) line.push_back(FormatNumber(result.q[v], "%.9f"));
    if (joints) {
      const double miss = (calibrated_path.Evaluate(calibrated, start.data()).topRightCorner<3, 1>() - position).norm();
      line.push_back(FormatNumber(miss, "%.9f"));
      uncompensated_sum += miss;
      ++uncompensated_count;
    } else {
      line.push_back("");
    }
    line.push_back(FormatNumber(result.position_error_m, "%.3e"));
    if (!positions) line.push_back(FormatNumber(result.orientation_error_rad, "%.3e"));
    line.push_back(ok ? "1" : "0");
    double change = 0;
    for (int v : vars) change = std::max(change, std::abs(result.q[v] - start[v]));
    line.push_back(joints ? FormatNumber(change, "%.6f") : "");
    const double conditioning =
        std::min(joints ? Conditioning(calibrated, calibrated_path, vars, start, length, positions) : 1.0,
                 Conditioning(calibrated, calibrated_path, vars, result.q, length, positions));
    line.push_back(FormatNumber(conditioning, "%.4f"));
    std::string flag;
    if (ok && joints && change > limits.max_change_rad) flag = "large_change";
    if (ok && conditioning < limits.min_conditioning) flag += flag.empty() ? "near_singularity" : ";near_singularity";
    line.push_back(flag);
    if (!flag.empty()) {
      ++summary.flagged;
      if (summary.flagged <= 20) {
        summary.flagged_lines += (summary.flagged > 1 ? ", " : "") + std::to_string(rows.line[r]);
      }
    }
    lines.push_back(std::move(line));
    ++summary.targets;
    if (!ok) {
      ++summary.failed;
      if (summary.failed <= 20) {
        summary.failed_lines += (summary.failed > 1 ? ", " : "") + std::to_string(rows.line[r]);
      }
    }
    summary.max_residual_m = std::max(summary.max_residual_m, result.position_error_m);
  }
  if (uncompensated_count > 0) summary.mean_uncompensated_m = uncompensated_sum / uncompensated_count;
  WriteCsv(out, header, lines, "compensated joint targets by calib correct");
  return summary;
}

}  // namespace calib
