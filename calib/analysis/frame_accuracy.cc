#include "calib/analysis/frame_accuracy.h"

#include <ceres/jet.h>

#include <Eigen/Geometry>
#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <map>
#include <cstdio>
#include <memory>
#include <random>

#include "calib/engine/parameters.h"
#include "datasets/io/csv.h"
#include "datasets/io/sample_io.h"
#include "models/base/errors.h"
#include "models/base/quantity.h"
#include "models/transform.h"
#include "models/kinematic_path.h"

namespace calib {
namespace {

// d(M_k)/dx for the N values of a step's block, through jets.
template <int N>
void StepDerivatives(const KinematicPath& path,
                     const PathStep& s,
                     const double* x,
                     const double* q,
                     Eigen::Matrix4d* M,
                     std::vector<Eigen::Matrix4d>* dM) {
  using Jet = ceres::Jet<double, N>;
  Matrix4<Jet> A;
  if (s.kind == PathStep::kLink) {
    Jet p[N];
    for (int i = 0; i < N; ++i) p[i] = Jet(x[i], i);
    A = KinematicPath::LinkTransform<Jet>(s, p, Jet(s.variable < 0 ? 0.0 : q[s.variable]));
  } else {
    (void)path;
    Jet t[3], r[4];
    for (int i = 0; i < 3; ++i) t[i] = Jet(x[i], i);
    for (int i = 0; i < 4; ++i) r[i] = Jet(x[3 + i], 3 + i);
    A = KinematicPath::FrameTransform<Jet>(s, t, r);
  }
  dM->assign(N, Eigen::Matrix4d::Zero());
  for (int r = 0; r < 4; ++r) {
    for (int c = 0; c < 4; ++c) {
      (*M)(r, c) = A(r, c).a;
      for (int i = 0; i < N; ++i) (*dM)[i](r, c) = A(r, c).v[i];
    }
  }
}

void StepMatrixDerivatives(const KinematicPath& path,
                 const PathStep& s,
                 int size,
                 const double* x,
                 const double* q,
                 Eigen::Matrix4d* M,
                 std::vector<Eigen::Matrix4d>* dM) {
  WithStepBlockSize(size, [&](auto n) { StepDerivatives<decltype(n)::value>(path, s, x, q, M, dM); });
}

Eigen::Vector3d Vee(const Eigen::Matrix3d& A) {
  return 0.5 * Eigen::Vector3d(A(2, 1) - A(1, 2), A(0, 2) - A(2, 0), A(1, 0) - A(0, 1));
}

double Rms(const std::vector<double>& v) {
  if (v.empty()) return 0;
  double s = 0;
  for (double x : v) s += x * x;
  return std::sqrt(s / v.size());
}

double RotationAngle(const Eigen::Matrix3d& A, const Eigen::Matrix3d& B) {
  return Eigen::AngleAxisd(A.transpose() * B).angle();
}

struct Target {
  std::string name, joint;
  Attachment at;
  bool setup = false;
  bool point = false;
};

// Every joint's frame and every model frame but the reference itself.
std::vector<Target> Targets(const CalibrationProblem& p, int reference) {
  const RobotModel& m = *p.model;
  std::vector<Target> out;
  for (size_t j = 0; j < m.joints.size(); ++j) {
    Target t;
    t.joint = m.joints[j].name;
    t.name = m.joints[j].link.empty() ? t.joint : m.joints[j].link;
    t.at = m.JointAttachment(static_cast<int>(j));
    out.push_back(t);
  }
  for (size_t f = 0; f < m.frames.size(); ++f) {
    if (static_cast<int>(f) == reference) continue;
    Target t;
    t.name = m.frames[f].name;
    t.joint = m.frames[f].parent_joint < 0 ? "" : m.joints[m.frames[f].parent_joint].name;
    m.FrameAttachment(t.name, &t.at);
    t.setup = p.setup[m.TranslationBlock(static_cast<int>(f))];
    // A set-up frame whose rotation is not calibrated is used as a point
    // (a reflector, a probe tip): its orientation is nobody's concern.
    t.point = t.setup && !p.parameters.AnyFree(m.RotationBlock(static_cast<int>(f)));
    out.push_back(t);
  }
  return out;
}

// The set-up frame at the root the first measuring dataset starts from, or -1.
int ReferenceFrame(const CalibrationProblem& p) {
  for (const Dataset& d : p.datasets) {
    const KinematicPath* path = d.builder->MeasuredPath();
    if (!path) continue;
    const int f = path->from_frame();
    if (f >= 0 && p.model->frames[f].parent_joint < 0 && p.setup[p.model->TranslationBlock(f)]) return f;
    return -1;
  }
  return -1;
}

// The free columns of the analysis (physical units) and its unseen
// directions: +1 on a dependent value, -beta on the base (J v = 0).
struct UnseenDirections {
  std::vector<int> free_column;      // the layout column of each free column
  Eigen::MatrixXd unseen;            // free columns x dependent values
  Eigen::VectorXd scale;             // the analysis' column scales
  std::vector<double> unseen_norm;   // each direction's norm in the analysis' units
  std::vector<double> largest_term;  // the unit the direction's words are given in
  std::vector<bool> by_prior;        // the dependent value has a prior
};

UnseenDirections UnseenDirectionsOf(const CalibrationProblem& p,
                                    const Identifiability& id,
                                    const std::map<std::string, int>& column_of) {
  UnseenDirections u;
  const int nf = static_cast<int>(id.columns.size());
  const size_t nd = id.dependent.size();
  u.free_column.resize(nf);
  for (int j = 0; j < nf; ++j) u.free_column[j] = column_of.at(id.columns[j].name);
  u.unseen = Eigen::MatrixXd::Zero(nf, nd);
  for (size_t d = 0; d < nd; ++d) {
    u.unseen(id.dependent[d], d) = 1.0;
    for (size_t k = 0; k < id.base.size(); ++k) u.unseen(id.base[k], d) = -id.beta(k, d);
  }
  u.scale.resize(nf);
  for (int j = 0; j < nf; ++j) u.scale[j] = id.columns[j].scale;
  u.unseen_norm.resize(nd);
  u.largest_term.assign(nd, 1.0);
  for (size_t d = 0; d < nd; ++d) {
    const Eigen::VectorXd scaled = u.unseen.col(d).cwiseQuotient(u.scale);
    u.unseen_norm[d] = scaled.norm();
    // The words' unit: the largest physical term among those the words keep.
    const double big = scaled.cwiseAbs().maxCoeff();
    double physical = 0;
    for (int j = 0; j < nf; ++j) {
      if (std::abs(scaled[j]) >= p.analysis.coefficient_cutoff * big) {
        physical = std::max(physical, std::abs(u.unseen(j, d)));
      }
    }
    if (physical > 0) u.largest_term[d] = physical;
  }
  u.by_prior.resize(nd);
  for (size_t d = 0; d < nd; ++d) {
    const FreeColumn& c = id.columns[id.dependent[d]];
    u.by_prior[d] = p.parameters.prior[c.block][c.coord].active;
  }
  return u;
}

// The covariance of the model's values only: the datasets' own blocks (a
// plane, a contact point) move no frame.
struct ModelCovariance {
  bool ok = false;
  std::vector<int> column;  // the layout column of each row
  Eigen::MatrixXd covariance;
};

ModelCovariance ModelCovarianceOf(const CalibrationProblem& p,
                                  const CovarianceReport& cov,
                                  const LayoutColumns& layout) {
  ModelCovariance out;
  out.ok = cov.ok;
  std::vector<int> cov_index;
  if (cov.ok) {
    for (size_t k = 0; k < cov.parameters.size(); ++k) {
      const int c = layout.column_of.at(cov.parameters[k]);
      if (layout.coords[c].block >= p.layout.num_model_blocks()) continue;
      out.column.push_back(c);
      cov_index.push_back(static_cast<int>(k));
    }
  }
  out.covariance.resize(cov_index.size(), cov_index.size());
  for (size_t a = 0; a < cov_index.size(); ++a) {
    for (size_t b = 0; b < cov_index.size(); ++b) out.covariance(a, b) = cov.covariance(cov_index[a], cov_index[b]);
  }
  return out;
}

// The samples' configurations (the prediction's) and the held-out ones (the
// truth's comparison).
struct SampleConfigurations {
  std::vector<std::vector<double>> measured;
  std::vector<std::vector<double>> held_out;
};

SampleConfigurations SampleConfigurationsOf(const CalibrationProblem& p) {
  SampleConfigurations out;
  for (const Dataset& d : p.datasets) {
    for (const std::vector<double>& q : d.builder->Configurations()) out.measured.push_back(q);
    out.held_out.insert(out.held_out.end(), d.held_out.begin(), d.held_out.end());
  }
  // At most 300 of them, evenly spread: the prediction's mean converges long before.
  if (out.measured.size() > 300) {
    std::vector<std::vector<double>> thin;
    for (size_t i = 0; i < 300; ++i) thin.push_back(out.measured[i * out.measured.size() / 300]);
    out.measured.swap(thin);
  }
  return out;
}

// What judging every frame shares.
struct FrameJudge {
  const CalibrationProblem& p;
  const Identifiability& id;
  const ParameterValues& solution;
  const LayoutColumns& layout;
  const UnseenDirections& unseen;
  const ModelCovariance& cov;
  const SampleConfigurations& samples;
  const std::vector<std::vector<double>>& workspace;
  const std::optional<ParameterValues>& truth;
};

// How far a frame's pose moves, the largest over the configurations judged:
// its scaled pose Jacobian as a whole, and along each unseen direction per
// unit of its scaled norm (the analysis' units) and per unit of its largest
// term (`motions`, as the words give it).
struct UnseenReach {
  double pos_all = 0, rot_all = 0;
  std::vector<double> pos_scaled, rot_scaled;
  std::vector<UnseenMotion> motions;
};

// The pose Jacobian over the free columns (physical) at `q`; every column into `full`.
Eigen::MatrixXd FreeJacobian(const FrameJudge& j,
                             const KinematicPath& path,
                             const std::vector<double>& q,
                             Eigen::MatrixXd* full) {
  Eigen::Matrix4d T;
  *full = PoseJacobian(path, j.p.layout, j.solution, q, j.layout, &T);
  const int nf = static_cast<int>(j.unseen.free_column.size());
  Eigen::MatrixXd Jf(6, nf);
  for (int k = 0; k < nf; ++k) Jf.col(k) = full->col(j.unseen.free_column[k]);
  return Jf;
}

void AddReach(const UnseenDirections& u, const Eigen::MatrixXd& Jf, UnseenReach* reach) {
  const Eigen::MatrixXd Js = Jf * u.scale.asDiagonal();
  reach->pos_all = std::max(reach->pos_all, Js.topRows<3>().norm());
  reach->rot_all = std::max(reach->rot_all, Js.bottomRows<3>().norm());
  const Eigen::MatrixXd E = Jf * u.unseen;  // physical: per unit of the largest term
  for (size_t d = 0; d < u.unseen_norm.size(); ++d) {
    const int c = static_cast<int>(d);
    UnseenMotion& motion = reach->motions[d];
    reach->pos_scaled[d] = std::max(reach->pos_scaled[d], E.col(c).head<3>().norm() / u.unseen_norm[d]);
    reach->rot_scaled[d] = std::max(reach->rot_scaled[d], E.col(c).tail<3>().norm() / u.unseen_norm[d]);
    motion.position_m = std::max(motion.position_m, E.col(c).head<3>().norm() / u.largest_term[d]);
    motion.orientation_rad = std::max(motion.orientation_rad, E.col(c).tail<3>().norm() / u.largest_term[d]);
  }
}

// The covariance's prediction over `qs` into `region`, the unseen
// directions' reach there into `reach`.
void AccumulateRegion(const FrameJudge& j,
                      const KinematicPath& path,
                      const std::vector<std::vector<double>>& qs,
                      UnseenReach* reach,
                      RegionAccuracy* region) {
  region->configurations = static_cast<int>(qs.size());
  std::vector<double> pos_std, rot_std;
  for (const std::vector<double>& q : qs) {
    Eigen::MatrixXd full;
    const Eigen::MatrixXd Jf = FreeJacobian(j, path, q, &full);
    AddReach(j.unseen, Jf, reach);
    if (j.cov.ok) {
      Eigen::MatrixXd Jc(6, j.cov.column.size());
      for (size_t c = 0; c < j.cov.column.size(); ++c) Jc.col(c) = full.col(j.cov.column[c]);
      const Eigen::MatrixXd P = Jc * j.cov.covariance * Jc.transpose();
      pos_std.push_back(std::sqrt(std::max(0.0, P.topLeftCorner<3, 3>().trace())));
      rot_std.push_back(std::sqrt(std::max(0.0, P.bottomRightCorner<3, 3>().trace())));
    }
  }
  region->predicted = j.cov.ok;
  region->position_std_m = Rms(pos_std);
  region->orientation_std_rad = Rms(rot_std);
}

// Determined: no unseen direction moves the frame by more than a tolerance
// of what its whole scaled Jacobian does (its orientation not judged for a point).
void MarkUndetermined(const UnseenDirections& u, const UnseenReach& reach, bool point, FrameView* view) {
  constexpr double kTolerance = 1e-6;
  for (size_t d = 0; d < u.unseen_norm.size(); ++d) {
    const bool moves_position = reach.pos_scaled[d] > kTolerance * reach.pos_all;
    const bool moves_orientation = reach.rot_scaled[d] > kTolerance * reach.rot_all && !point;
    view->position_determined &= !moves_position;
    view->orientation_determined &= !moves_orientation;
    if (moves_position || moves_orientation) {
      view->unseen.push_back(reach.motions[d]);
      view->prediction_complete &= u.by_prior[d];
    }
  }
}

// Against the truth: the pose in the path's start frame under each model's values.
void CompareWithTruth(const FrameJudge& j,
                      const KinematicPath& path,
                      const std::vector<std::vector<double>>& qs,
                      RegionAccuracy* region) {
  if (qs.empty()) return;
  std::vector<double> np, nr, cp, cr;
  for (const std::vector<double>& q : qs) {
    const Eigen::Matrix4d Tt = path.Evaluate(*j.truth, q.data());
    const Eigen::Matrix4d Tn = path.Evaluate(j.p.initial, q.data());
    const Eigen::Matrix4d Tc = path.Evaluate(j.solution, q.data());
    np.push_back((Tn.topRightCorner<3, 1>() - Tt.topRightCorner<3, 1>()).norm());
    cp.push_back((Tc.topRightCorner<3, 1>() - Tt.topRightCorner<3, 1>()).norm());
    nr.push_back(RotationAngle(Tn.topLeftCorner<3, 3>(), Tt.topLeftCorner<3, 3>()));
    cr.push_back(RotationAngle(Tc.topLeftCorner<3, 3>(), Tt.topLeftCorner<3, 3>()));
  }
  region->has_truth = true;
  region->truth_configurations = static_cast<int>(qs.size());
  region->nominal_position_m = Rms(np);
  region->calibrated_position_m = Rms(cp);
  region->nominal_orientation_rad = Rms(nr);
  region->calibrated_orientation_rad = Rms(cr);
}

// The frame at the end of `path` judged from the path's start; `moved`
// whether any free value moves it there.
void JudgeView(const FrameJudge& j, const KinematicPath& path, bool point, FrameView* view, bool* moved) {
  const size_t nd = j.id.dependent.size();
  UnseenReach reach;
  reach.pos_scaled.assign(nd, 0);
  reach.rot_scaled.assign(nd, 0);
  reach.motions.resize(nd);
  for (size_t d = 0; d < nd; ++d) reach.motions[d].words = j.id.unidentifiable[d].words;
  // The reach is over both regions: a frame is determined or not, not per region.
  AccumulateRegion(j, path, j.samples.measured, &reach, &view->measured);
  AccumulateRegion(j, path, j.workspace, &reach, &view->workspace);
  *moved = reach.pos_all > 0 || reach.rot_all > 0;
  MarkUndetermined(j.unseen, reach, point, view);
  if (j.truth) {
    CompareWithTruth(j, path, j.samples.held_out, &view->measured);
    CompareWithTruth(j, path, j.workspace, &view->workspace);
  }
}

// A target seen from the reference frame (`reference_at`; null: the root)
// and from the root.
FrameAccuracy JudgeTarget(const FrameJudge& j, const Target& target, const Attachment* reference_at) {
  const RobotModel& model = *j.p.model;
  FrameAccuracy f;
  f.name = target.name;
  f.joint = target.joint;
  f.setup = target.setup;
  f.point = target.point;
  JudgeView(j, KinematicPath(model, reference_at ? *reference_at : Attachment(), target.at), f.point, &f, &f.moved);
  if (reference_at) {
    bool moved_in_root = false;
    JudgeView(j, KinematicPath(model, Attachment(), target.at), f.point, &f.root, &moved_in_root);
  } else {
    f.root = f;
  }
  return f;
}

// The frames the datasets measure whose accuracy does not carry to the
// workspace: a sentence each.
std::vector<std::string> ExtrapolationWarnings(const CalibrationProblem& p, const std::vector<FrameAccuracy>& frames) {
  std::vector<std::string> measured_frames;
  for (const Dataset& d : p.datasets) {
    const KinematicPath* path = d.builder->MeasuredPath();
    if (path && path->to_frame() >= 0) measured_frames.push_back(p.model->frames[path->to_frame()].name);
  }
  std::vector<std::string> out;
  for (const FrameAccuracy& f : frames) {
    if (std::find(measured_frames.begin(), measured_frames.end(), f.name) == measured_frames.end()) continue;
    const double near = f.measured.position_std_m, far = f.workspace.position_std_m;
    if (!f.measured.predicted || !(near > 0) || !(far > kExtrapolation * near)) continue;
    char line[400];
    std::snprintf(line,
                  sizeof line,
                  "the data determine the model only near where they were taken: %s's predicted error is %.3g mm "
                  "over the workspace against %.3g mm over the configurations measured (%.0fx); measure where the "
                  "robot will work, or give the robot's tolerances as priors",
                  f.name.c_str(),
                  1e3 * far,
                  1e3 * near,
                  far / near);
    out.push_back(line);
  }
  return out;
}

}  // namespace

LayoutColumns ColumnsOf(const ParameterLayout& layout) {
  LayoutColumns out;
  out.coords = Coordinates(layout);
  out.offset.assign(layout.size(), 0);
  for (int b = 1; b < layout.size(); ++b) out.offset[b] = out.offset[b - 1] + layout[b - 1].TangentSize();
  out.columns = static_cast<int>(out.coords.size());
  for (int k = 0; k < out.columns; ++k) out.column_of[out.coords[k].name] = k;
  return out;
}

Eigen::MatrixXd PoseJacobian(const KinematicPath& path,
                             const ParameterLayout& layout,
                             const ParameterValues& values,
                             const std::vector<double>& q,
                             const LayoutColumns& columns,
                             Eigen::Matrix4d* pose) {
  const std::vector<int>& offset = columns.offset;
  const std::vector<PathStep>& steps = path.steps();
  const size_t n = steps.size();
  std::vector<Eigen::Matrix4d> M(n);
  std::vector<std::vector<Eigen::Matrix4d>> dM(n);  // per ambient value of the step's block(s)
  for (size_t k = 0; k < n; ++k) {
    const PathStep& s = steps[k];
    if (s.kind == PathStep::kFixed) {
      M[k] = s.fixed;
    } else if (s.kind == PathStep::kLink) {
      StepMatrixDerivatives(path, s, layout[s.block].size, values[s.block].data(), q.data(), &M[k], &dM[k]);
    } else {
      double x[7];
      for (int i = 0; i < 3; ++i) x[i] = values[s.block][i];
      for (int i = 0; i < 4; ++i) x[3 + i] = values[s.block + 1][i];
      StepMatrixDerivatives(path, s, 7, x, q.data(), &M[k], &dM[k]);
    }
  }
  std::vector<Eigen::Matrix4d> suffix(n + 1, Eigen::Matrix4d::Identity());
  for (size_t k = n; k-- > 0;) suffix[k] = M[k] * suffix[k + 1];
  const Eigen::Matrix4d T = suffix[0];
  *pose = T;
  const Eigen::Matrix3d Rt = T.topLeftCorner<3, 3>().transpose();
  Eigen::MatrixXd J = Eigen::MatrixXd::Zero(6, columns.columns);
  // One column of the pose's derivative from d(M_k) for a value of step k.
  auto column = [&](const Eigen::Matrix4d& prefix, const Eigen::Matrix4d& d, size_t k) {
    const Eigen::Matrix4d D = prefix * d * suffix[k + 1];
    Eigen::Matrix<double, 6, 1> c;
    c.head<3>() = D.topRightCorner<3, 1>();
    c.tail<3>() = Vee(D.topLeftCorner<3, 3>() * Rt);
    return c;
  };
  Eigen::Matrix4d prefix = Eigen::Matrix4d::Identity();
  for (size_t k = 0; k < n; ++k) {
    const PathStep& s = steps[k];
    if (s.kind == PathStep::kLink) {
      // Joint blocks are Euclidean: tangent = ambient.
      for (size_t c = 0; c < dM[k].size(); ++c) J.col(offset[s.block] + c) += column(prefix, dM[k][c], k);
    } else if (s.kind == PathStep::kFrame) {
      for (int c = 0; c < 3; ++c) J.col(offset[s.block] + c) += column(prefix, dM[k][c], k);
      // The rotation's tangent through its manifold: d/dt = sum_j d/dx_j dx_j/dt.
      const std::unique_ptr<ceres::Manifold> manifold(layout[s.block + 1].manifold({}));
      Eigen::Matrix<double, 4, 3, Eigen::RowMajor> plus;
      manifold->PlusJacobian(values[s.block + 1].data(), plus.data());
      for (int t = 0; t < 3; ++t) {
        Eigen::Matrix4d d = Eigen::Matrix4d::Zero();
        for (int j = 0; j < 4; ++j) d += dM[k][3 + j] * plus(j, t);
        J.col(offset[s.block + 1] + t) += column(prefix, d, k);
      }
    }
    prefix = prefix * M[k];
  }
  return J;
}

FrameAccuracyReport AnalyzeFrameAccuracy(const CalibrationProblem& p,
                                         const AnalyzedRun& run,
                                         const std::vector<std::vector<double>>& workspace,
                                         const std::string& workspace_source) {
  FrameAccuracyReport out;
  out.workspace_source = workspace_source;
  const RobotModel& model = *p.model;
  const int reference = ReferenceFrame(p);
  Attachment ref_at;
  if (reference >= 0) {
    out.reference = model.frames[reference].name;
    model.FrameAttachment(model.frames[reference].name, &ref_at);
  }
  const Identifiability& id = run.at_solution.identifiability;
  const LayoutColumns layout = ColumnsOf(p.layout);
  const UnseenDirections unseen = UnseenDirectionsOf(p, id, layout.column_of);
  const ModelCovariance cov = ModelCovarianceOf(p, run.at_solution.covariance, layout);
  const SampleConfigurations samples = SampleConfigurationsOf(p);
  const std::optional<ParameterValues> truth = TruthValues(p);
  const FrameJudge judge{p, id, run.run.trials[run.run.best].final, layout, unseen, cov, samples, workspace, truth};
  for (const Target& target : Targets(p, reference)) {
    FrameAccuracy f = JudgeTarget(judge, target, reference >= 0 ? &ref_at : nullptr);
    if (f.moved && (!f.position_determined || !f.orientation_determined)) ++out.undetermined;
    out.frames.push_back(std::move(f));
  }
  // The frames the datasets measure: does their accuracy carry to the workspace?
  out.extrapolation = ExtrapolationWarnings(p, out.frames);
  return out;
}

nlohmann::json FrameAccuracyJson(const FrameAccuracyReport& r) {
  auto region_json = [](const RegionAccuracy& a) {
    nlohmann::json j = {
        {"configurations", a.configurations},
        {"predicted_position_std_m", a.predicted ? nlohmann::json(a.position_std_m) : nlohmann::json(nullptr)},
        {"predicted_orientation_std_rad", a.predicted ? nlohmann::json(a.orientation_std_rad) : nlohmann::json(nullptr)}};
    if (a.has_truth) {
      j["truth"] = {{"configurations", a.truth_configurations},
                    {"nominal_position_rms_m", a.nominal_position_m},
                    {"calibrated_position_rms_m", a.calibrated_position_m},
                    {"nominal_orientation_rms_rad", a.nominal_orientation_rad},
                    {"calibrated_orientation_rms_rad", a.calibrated_orientation_rad}};
    }
    return j;
  };
  auto view_json = [&](const FrameView& v) {
    nlohmann::json unseen = nlohmann::json::array();
    for (const UnseenMotion& u : v.unseen) {
      unseen.push_back({{"combination", u.words},
                        {"position_m_per_unit", u.position_m},
                        {"orientation_rad_per_unit", u.orientation_rad}});
    }
    return nlohmann::json{{"position_determined", v.position_determined},
                          {"orientation_determined", v.orientation_determined},
                          {"unseen", unseen},
                          {"prediction_complete", v.prediction_complete},
                          {"measured_region", region_json(v.measured)},
                          {"workspace", region_json(v.workspace)}};
  };
  nlohmann::json frames = nlohmann::json::array();
  for (const FrameAccuracy& f : r.frames) {
    nlohmann::json j = view_json(f);
    j["name"] = f.name;
    j["joint"] = f.joint;
    j["setup"] = f.setup;
    j["point"] = f.point;
    j["moved_by_free_values"] = f.moved;
    if (r.reference != "root") j["in_root_frame"] = view_json(f.root);
    frames.push_back(j);
  }
  return {{"reference_frame", r.reference},
          {"workspace", r.workspace_source},
          {"undetermined_frames", r.undetermined},
          {"extrapolation", r.extrapolation},
          {"frames", frames}};
}

std::string UndeterminedFramesLine(const FrameAccuracyReport& r) {
  if (r.undetermined == 0) return "";
  std::string names;
  for (const FrameAccuracy& f : r.frames) {
    if (!f.moved || (f.position_determined && f.orientation_determined)) continue;
    names += (names.empty() ? "" : ", ") + f.name;
    if (f.position_determined) names += " (orientation)";
    if (f.orientation_determined) names += " (position)";
  }
  return std::to_string(r.undetermined) + " frame" + (r.undetermined == 1 ? " is" : "s are") +
         " not determined by these data; their calibrated pose is the nominal one plus a part the data cannot see: " +
         names + " (report: Accuracy of every frame)";
}

namespace {

// `text` right-aligned in `width` characters (µ counts as one, though two bytes).
std::string PadLeft(const std::string& text, size_t width) {
  size_t chars = 0;
  for (const char c : text) chars += (static_cast<unsigned char>(c) & 0xC0) != 0x80;
  return chars >= width ? text : std::string(width - chars, ' ') + text;
}

const char* DeterminedWords(const FrameAccuracy& f) {
  if (!f.moved) return "held";
  if (f.position_determined && f.orientation_determined) return "determined";
  if (f.position_determined) return "position only";
  return f.orientation_determined ? "orientation only" : "not determined";
}

// One frame's console line: name, determined or not, predicted 1 sigma
// (position, orientation), and against the truth when there is one.
std::string FrameAccuracyLine(const FrameAccuracy& f) {
  char head[128];
  std::snprintf(head, sizeof head, "  %-22s %-16s", f.name.c_str(), DeterminedWords(f));
  std::string line = head;
  line += PadLeft(f.workspace.predicted ? Length(f.workspace.position_std_m) : "n/a", 10);
  line += PadLeft(f.point ? "(a point)" : f.workspace.predicted ? Angle(f.workspace.orientation_std_rad) : "n/a", 13);
  if (f.measured.has_truth) {
    line += "   truth " + Length(f.measured.nominal_position_m) + " -> " + Length(f.measured.calibrated_position_m);
    if (!f.point) {
      line += ", " + Angle(f.measured.nominal_orientation_rad) + " -> " + Angle(f.measured.calibrated_orientation_rad);
    }
  }
  return line;
}

}  // namespace

std::vector<std::string> FrameAccuracyLines(const FrameAccuracyReport& r) {
  std::vector<std::string> out;
  bool truth = false;
  for (const FrameAccuracy& f : r.frames) truth |= f.measured.has_truth;
  out.push_back("frame accuracy in '" + r.reference + "' (predicted 1 sigma over the workspace: position, orientation" +
                (truth ? "; vs truth on held-out configurations, nominal -> calibrated" : "") + "):");
  for (const FrameAccuracy& f : r.frames) {
    if (!f.joint.empty() && f.name == f.joint) continue;  // a joint's frame without a link name: see the report
    out.push_back(FrameAccuracyLine(f));
  }
  return out;
}

std::vector<std::string> UndeterminedFrameWarnings(const FrameAccuracyReport& r) {
  std::vector<std::string> out;
  for (const FrameAccuracy& f : r.frames) {
    if (!f.moved || (f.position_determined && f.orientation_determined)) continue;
    std::string what = !f.position_determined && !f.orientation_determined ? "position and orientation"
                       : !f.position_determined                          ? "position"
                                                                          : "orientation";
    std::string line = f.name + ": these data do not determine its " + what +
                       "; its calibrated pose is the nominal one plus a part they cannot see";
    if (!f.unseen.empty()) line += " (" + f.unseen.front().words + (f.unseen.size() > 1 ? ", and others)" : ")");
    out.push_back(line);
  }
  return out;
}

std::vector<WorkspacePrediction> PredictMeasuredFrames(const CalibrationProblem& p,
                                                       const AnalyzedRun& run,
                                                       const FrameAccuracyReport& report,
                                                       const std::vector<std::vector<double>>& workspace) {
  std::vector<WorkspacePrediction> out;
  if (run.run.best < 0) return out;
  const RobotModel& model = *p.model;
  const LayoutColumns layout = ColumnsOf(p.layout);
  const ModelCovariance cov = ModelCovarianceOf(p, run.at_solution.covariance, layout);
  const ParameterValues& solution = run.run.trials[run.run.best].final;
  for (const Dataset& d : p.datasets) {
    const KinematicPath* measured = d.builder->MeasuredPath();
    if (!measured || measured->to_frame() < 0) continue;
    const std::string& name = model.frames[measured->to_frame()].name;
    if (std::any_of(out.begin(), out.end(), [&](const WorkspacePrediction& w) { return w.frame == name; })) continue;
    WorkspacePrediction w;
    w.frame = name;
    w.predicted = cov.ok;
    for (const FrameAccuracy& f : report.frames) {
      if (f.name == name) w.complete = f.root.position_determined && f.root.prediction_complete;
    }
    Attachment at;
    model.FrameAttachment(name, &at);
    const KinematicPath path(model, Attachment(), at);
    for (const std::vector<double>& q : workspace) {
      Eigen::Matrix4d T;
      const Eigen::MatrixXd full = PoseJacobian(path, p.layout, solution, q, layout, &T);
      w.position_m.push_back(T.topRightCorner<3, 1>());
      if (!cov.ok) continue;
      Eigen::MatrixXd Jc(3, cov.column.size());
      for (size_t c = 0; c < cov.column.size(); ++c) Jc.col(c) = full.col(cov.column[c]).head<3>();
      w.position_std_m.push_back(std::sqrt(std::max(0.0, (Jc * cov.covariance * Jc.transpose()).trace())));
    }
    out.push_back(std::move(w));
  }
  return out;
}

}  // namespace calib
