#include "calib/analysis/compensation.h"

#include <Eigen/Geometry>
#include <Eigen/SVD>
#include <algorithm>
#include <cmath>

#include "datasets/io/csv.h"
#include "datasets/io/sample_io.h"
#include "datasets/simulators/inverse_kinematics.h"
#include "models/base/eigen_decompositions.h"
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

// Both models move the frame, with the same joints.
void CheckSameJoints(const RobotModel& nominal,
                     const RobotModel& calibrated,
                     const std::string& frame,
                     const std::vector<int>& vars,
                     const std::vector<int>& calibrated_vars) {
  if (vars.empty()) {
    throw InputError("correct: --frame: no joint moves frame '" + frame + "' of robot '" + nominal.name +
                     "': there is nothing to compensate (name the tool or flange)");
  }
  if (calibrated_vars != vars) {
    throw InputError("correct: --frame: the calibrated robot '" + calibrated.name + "' moves frame '" + frame +
                     "' with other joints than the nominal '" + nominal.name + "'");
  }
}

// The targets' CSV: joint targets of the path (`joints`), wanted positions
// (`positions`: `data` names their x, y, z columns) or both.
struct TargetTable {
  CsvTable table;
  bool positions = false;
  bool joints = false;
  std::vector<std::string> data;
  JointRows rows;
};

TargetTable ReadTargets(const std::filesystem::path& targets,
                        const RobotModel& nominal,
                        const std::string& frame,
                        const std::vector<int>& vars) {
  TargetTable t;
  t.table = ReadCsv(targets);
  const CsvTable& table = t.table;
  if (table.rows.empty()) throw InputError(table.file + ": no targets");
  t.positions = table.Column("x") >= 0 || table.Column("y") >= 0 || table.Column("z") >= 0;
  std::string missing;
  for (int v : vars) {
    if (table.Column(nominal.variables[v].name) < 0) {
      missing += (missing.empty() ? "'" : ", '") + nominal.variables[v].name + "'";
    }
  }
  t.joints = missing.empty();
  if (!t.positions && !t.joints) {
    throw InputError(table.file + ": missing joint column(s) " + missing +
                     ": expected the joint columns of the path to '" + frame +
                     "' (targets taught with the nominal model) or x, y, z (wanted positions, root frame)");
  }
  if (t.positions) {
    for (const char* c : {"x", "y", "z"}) {
      if (table.Column(c) < 0) throw InputError(table.file + ": missing column '" + std::string(c) + "'");
      t.data.push_back(c);
    }
  }
  t.rows = ReadJointRows(table, nominal, t.joints ? vars : std::vector<int>{}, t.data);
  return t;
}

// The input columns, then what CompensateTargets adds (compensation.h).
std::vector<std::string> OutputHeader(const TargetTable& t, const RobotModel& nominal, const std::vector<int>& vars) {
  std::vector<std::string> header = t.table.header;
  for (int v : vars) header.push_back(nominal.variables[v].name + "_compensated");
  for (const char* c : {"uncompensated_error_m", "residual_m"}) header.push_back(c);
  if (!t.positions) header.push_back("orientation_residual_rad");
  for (const char* c : {"ok", "max_change_rad", "conditioning", "flag"}) header.push_back(c);
  return header;
}

// What compensating every target shares. Each model goes through its own
// path to the frame (conventions, axes, chain bases may differ: a URDF
// nominal and the run's robot_dh.json), over the same joints `vars`.
struct Compensation {
  const RobotModel& nominal;
  const RobotModel& calibrated;
  const KinematicPath& path;
  const KinematicPath& calibrated_path;
  const std::vector<int>& vars;
  const TargetTable& targets;
  double length;  // [m] per rad of orientation in the conditioning
  const CompensationLimits& limits;
};

// The summary, and the sum of the misses of the nominal joints for its mean.
struct Tally {
  CompensationSummary summary;
  double uncompensated_sum = 0;
  int uncompensated_count = 0;
};

// Row r's wanted pose (the nominal model at the taught joints, its position
// replaced by a wanted one) solved through the calibrated model from
// `start`: the taught joints, else the middle of the limits.
IkResult SolveTarget(const Compensation& c, size_t r, std::vector<double>* start, Eigen::Vector3d* position) {
  const TargetTable& t = c.targets;
  *start = t.rows.q[r];
  if (!t.joints) {
    for (int v : c.vars) (*start)[v] = 0.5 * (c.nominal.variables[v].lower + c.nominal.variables[v].upper);
  }
  const Eigen::Matrix4d wanted_nominal = c.path.Evaluate(c.nominal, start->data());
  *position = wanted_nominal.topRightCorner<3, 1>();
  if (t.positions) {
    for (int i = 0; i < 3; ++i) {
      (*position)[i] = t.table.NumberIn(r, t.table.Column(t.data[i]), -plausible::kLength_m, plausible::kLength_m, "m");
    }
  }
  IkOptions ik;
  ik.limit_margin_rad = 0;
  const IkSetup setup{c.calibrated_path, c.vars, *start};
  return t.positions ? SolvePosition(c.calibrated, setup, *position, ik)
                     : SolvePose(c.calibrated, setup, *position, wanted_nominal.topLeftCorner<3, 3>(), ik);
}

bool InsideLimits(const RobotModel& m, const std::vector<int>& vars, const std::vector<double>& q) {
  bool inside = true;
  for (int v : vars) {
    inside = inside && q[v] >= m.variables[v].lower - 1e-12 && q[v] <= m.variables[v].upper + 1e-12;
  }
  return inside;
}

// Why a reached compensation is suspect ("" when it is not).
std::string Flag(const CompensationLimits& limits, bool ok, bool joints, double change, double conditioning) {
  std::string flag;
  if (ok && joints && change > limits.max_change_rad) flag = "large_change";
  if (ok && conditioning < limits.min_conditioning) flag += flag.empty() ? "near_singularity" : ";near_singularity";
  return flag;
}

// A target's outcome into the summary (the first 20 flagged and failed lines by number).
void Count(int csv_line, bool ok, const std::string& flag, double residual_m, CompensationSummary* summary) {
  if (!flag.empty()) {
    ++summary->flagged;
    if (summary->flagged <= 20) {
      summary->flagged_lines += (summary->flagged > 1 ? ", " : "") + std::to_string(csv_line);
    }
  }
  ++summary->targets;
  if (!ok) {
    ++summary->failed;
    if (summary->failed <= 20) {
      summary->failed_lines += (summary->failed > 1 ? ", " : "") + std::to_string(csv_line);
    }
  }
  summary->max_residual_m = std::max(summary->max_residual_m, residual_m);
}

// Row r compensated: its output line; what it adds to the summary into `tally`.
std::vector<std::string> CompensateRow(const Compensation& c, size_t r, Tally* tally) {
  const bool joints = c.targets.joints, positions = c.targets.positions;
  std::vector<double> start;
  Eigen::Vector3d position;
  const IkResult result = SolveTarget(c, r, &start, &position);
  const bool ok = result.success && InsideLimits(c.calibrated, c.vars, result.q);
  std::vector<std::string> line = c.targets.table.rows[r];
  for (int v : c.vars) line.push_back(FormatNumber(result.q[v], "%.9f"));
  if (joints) {
    const double miss =
        (c.calibrated_path.Evaluate(c.calibrated, start.data()).topRightCorner<3, 1>() - position).norm();
    line.push_back(FormatNumber(miss, "%.9f"));
    tally->uncompensated_sum += miss;
    ++tally->uncompensated_count;
  } else {
    line.push_back("");
  }
  line.push_back(FormatNumber(result.position_error_m, "%.3e"));
  if (!positions) line.push_back(FormatNumber(result.orientation_error_rad, "%.3e"));
  line.push_back(ok ? "1" : "0");
  double change = 0;
  for (int v : c.vars) change = std::max(change, std::abs(result.q[v] - start[v]));
  line.push_back(joints ? FormatNumber(change, "%.6f") : "");
  const double conditioning =
      std::min(joints ? Conditioning(c.calibrated, c.calibrated_path, c.vars, start, c.length, positions) : 1.0,
               Conditioning(c.calibrated, c.calibrated_path, c.vars, result.q, c.length, positions));
  line.push_back(FormatNumber(conditioning, "%.4f"));
  const std::string flag = Flag(c.limits, ok, joints, change, conditioning);
  line.push_back(flag);
  Count(c.targets.rows.line[r], ok, flag, result.position_error_m, &tally->summary);
  return line;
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
  Attachment tip, calibrated_tip;
  nominal.FrameAttachment(frame, &tip);
  calibrated.FrameAttachment(frame, &calibrated_tip);
  const KinematicPath path(nominal, Attachment(), tip);
  const KinematicPath calibrated_path(calibrated, Attachment(), calibrated_tip);
  const std::vector<int>& vars = path.Variables();
  CheckSameJoints(nominal, calibrated, frame, vars, calibrated_path.Variables());
  const TargetTable table = ReadTargets(targets, nominal, frame, vars);
  const std::vector<std::string> header = OutputHeader(table, nominal, vars);
  const Compensation c{nominal, calibrated, path, calibrated_path, vars, table, length, limits};
  Tally tally;
  std::vector<std::vector<std::string>> lines;
  for (size_t r = 0; r < table.table.rows.size(); ++r) lines.push_back(CompensateRow(c, r, &tally));
  if (tally.uncompensated_count > 0) {
    tally.summary.mean_uncompensated_m = tally.uncompensated_sum / tally.uncompensated_count;
  }
  WriteCsv(out, header, lines, "compensated joint targets by calib correct");
  return tally.summary;
}

}  // namespace calib
