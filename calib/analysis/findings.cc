#include "calib/analysis/findings.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include <Eigen/Eigenvalues>

#include "calib/analysis/leverage.h"
#include "calib/analysis/monte_carlo.h"
#include "models/base/format.h"
#include "problems/planar/planar_kind.h"
#include "problems/point/point_kind.h"

namespace calib {
namespace {

// The value each base parameter's estimate should scatter around (see
// TruthEquivalent), by name, and the model error; nothing without a truth.
void AddTruthEquivalents(const CalibrationProblem& problem, const AnalyzedRun& run, RunFindings* f) {
  const std::optional<ParameterValues> truth = TruthValues(problem);
  if (!truth) return;
  const Identifiability& id = run.at_solution.identifiability;
  const TruthEquivalentResult te =
      TruthEquivalent(problem, problem.parameters, id, *truth, run.run.trials[run.run.best].final);
  for (size_t k = 0; k < te.values.size(); ++k) f->truth_equivalent[id.columns[id.base[k]].name] = te.values[k];
  if (!te.values.empty()) f->model_error_rms_m = te.model_error_rms_m;
}

std::optional<TruthCheck> CheckAgainstTruth(const CoordinateTable& table,
                                            const std::map<std::string, double>& truth_equivalent,
                                            const CovarianceReport& cov) {
  std::map<std::string, double> std_by_name;
  for (size_t i = 0; cov.ok && i < cov.parameters.size(); ++i) std_by_name[cov.parameters[i]] = cov.std[i];
  TruthCheck check;
  double z_sum = 0;
  for (size_t k = 0; k < table.coords.size(); ++k) {
    const std::string& name = table.coords[k].name;
    const auto eq = truth_equivalent.find(name);
    const auto sd = std_by_name.find(name);
    if (eq == truth_equivalent.end() || sd == std_by_name.end() || !(sd->second > 0)) continue;
    const double z = (table.final[k] - eq->second) / sd->second;
    check.z_scores[name] = z;
    check.beyond_3_sigma += std::abs(z) > 3;
    z_sum += z * z;
    check.z_max_abs = std::max(check.z_max_abs, std::abs(z));
    ++check.count;
  }
  if (check.count == 0) return std::nullopt;
  check.z_rms = std::sqrt(z_sum / check.count);
  return check;
}

// The direction (unseen first, then weak) that weighs most on `name`, in words.
std::string WeakDirectionOf(const Identifiability& id, const std::string& name) {
  const Combination* best = nullptr;
  double weight = 0.3;  // a direction in which the value hardly moves explains nothing
  for (const std::vector<Combination>* list : {&id.unidentifiable, &id.weakly_identifiable}) {
    for (const Combination& c : *list) {
      for (const Term& t : c.terms) {
        if (t.name == name && std::abs(t.coefficient) > weight) {
          weight = std::abs(t.coefficient);
          best = &c;
        }
      }
    }
    if (best) break;
  }
  return best ? best->words : std::string();
}

// Why the estimate of coordinate `k` is implausible, with the direction that
// let it drift; empty when it is not.
std::string ImplausibleNote(
    const CalibrationProblem& job, const Identifiability& id, const Coordinate& c, double nominal, double estimate) {
  const double change = estimate - nominal;
  const Prior& prior = job.parameters.prior[c.block][c.index];
  std::string flag;
  // A set-up value's nominal is a guess (a tracker's pose at the identity is
  // metres off): it is judged by where it ends (CheckPlausibility), not by how far it moved.
  const bool setup = c.block < static_cast<int>(job.setup.size()) && job.setup[c.block];
  if (!setup && std::abs(change) > (c.length ? kImplausibleLengthM : kImplausibleAngleRad)) {
    flag = "moved " + Fmt("%.4g", std::abs(change)) + (c.length ? " m" : " rad") + " from nominal";
  } else if (prior.active && prior.sigma > 0 &&
             std::abs(estimate - prior.mean) > kImplausiblePriorSigmas * prior.sigma) {
    flag = Fmt("%.1f", std::abs(estimate - prior.mean) / prior.sigma) + " prior σ from its prior mean";
  }
  if (flag.empty()) return flag;
  const std::string weak = WeakDirectionOf(id, c.name);
  return c.name + " " + flag +
         (weak.empty() ? ": no weak direction explains it; check the data and the model"
                       : "; it drifted along a direction the data hardly see: " + weak);
}

// Each sample's place (SamplePlace), in dataset and sample order.
std::vector<SamplePlace> SamplePlaces(const CalibrationProblem& p, const ParameterValues& values) {
  std::vector<SamplePlace> out;
  for (const Dataset& d : p.datasets) {
    const KinematicPath* measured = d.builder->MeasuredPath();
    const std::vector<std::vector<double>> qs = d.builder->Configurations();
    Attachment at;
    if (!measured || measured->to_frame() < 0 ||
        !p.model->FrameAttachment(p.model->frames[measured->to_frame()].name, &at)) {
      out.resize(out.size() + qs.size());
      continue;
    }
    const KinematicPath path(*p.model, Attachment(), at);
    std::vector<const double*> blocks;
    for (int b : path.blocks()) blocks.push_back(values[b].data());
    for (const std::vector<double>& q : qs) {
      out.push_back({true, path.Evaluate<double>(blocks.data(), q.data()).topRightCorner<3, 1>()});
    }
  }
  return out;
}

// A skin patch's centre and principal axes (largest spread first), from its taxels.
struct PatchAxes {
  Eigen::Vector3d centre = Eigen::Vector3d::Zero(), u = Eigen::Vector3d::UnitX(), v = Eigen::Vector3d::UnitY();
  Eigen::Vector2d Of(const Eigen::Vector3d& x) const { return {u.dot(x - centre), v.dot(x - centre)}; }
};
PatchAxes AxesOf(const SkinPatch& patch) {
  PatchAxes a;
  for (const Taxel& t : patch.taxels) a.centre += t.position / static_cast<double>(patch.taxels.size());
  Eigen::Matrix3d scatter = Eigen::Matrix3d::Zero();
  for (const Taxel& t : patch.taxels) scatter += (t.position - a.centre) * (t.position - a.centre).transpose();
  const Eigen::Matrix3d e = Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(scatter).eigenvectors();
  a.u = e.col(2);
  a.v = e.col(1);
  return a;
}

// The skin patches of dataset `d` (its samples' regions name them) with
// each sample at its measured point, the touched taxels' mean.
void AddSkinPatches(const CalibrationProblem& p, int d, int first, const std::vector<SampleResidual>& residuals,
                    std::vector<SurfaceMap>* out) {
  const Dataset& ds = p.datasets[d];
  const auto* points = dynamic_cast<const PointPathBuilder*>(ds.builder.get());
  if (!points || ds.sample_regions.size() != points->samples().size()) return;
  for (const SkinPatch& patch : p.model->skin) {
    if (patch.taxels.empty()) continue;
    const PatchAxes axes = AxesOf(patch);
    SurfaceMap m;
    m.dataset = ds.spec.name;
    m.name = patch.name;
    for (const Taxel& t : patch.taxels) m.taxels.push_back(axes.Of(t.position));
    for (size_t i = 0; i < ds.sample_regions.size(); ++i) {
      if (ds.sample_regions[i].name.rfind(patch.name + " ", 0) != 0) continue;
      const int k = first + static_cast<int>(i);
      m.samples.push_back(k);
      m.place_m.push_back(axes.Of(points->samples()[i].target));
      m.before_m.push_back(residuals[k].before_m);
      m.after_m.push_back(residuals[k].after_m);
    }
    if (!m.samples.empty()) out->push_back(std::move(m));
  }
}

// The planes of dataset `d`, each touch at its probe point within the plane
// (calibrated values) and its signed distance before and after.
void AddPlanes(const CalibrationProblem& p, int d, int first, const TrialResult& best, std::vector<SurfaceMap>* out) {
  const Dataset& ds = p.datasets[d];
  const auto* planar = dynamic_cast<const PlanarBuilder*>(ds.builder.get());
  if (!planar) return;
  const ConstBlocks before = DatasetView(p, d, best.initial), after = DatasetView(p, d, best.final);
  const std::vector<Plane>& planes = planar->measurement().planes;
  for (size_t k = 0; k < planes.size(); ++k) {
    const Eigen::Vector3d n = Eigen::Map<const Eigen::Vector3d>(after.own[2 * k]).normalized();
    // Two axes within the plane: from the root axis least along the normal.
    Eigen::Index least = 0;
    n.cwiseAbs().minCoeff(&least);
    const Eigen::Vector3d u = n.cross(Eigen::Vector3d::Unit(least)).normalized(), v = n.cross(u);
    SurfaceMap m;
    m.dataset = ds.spec.name;
    m.name = planes[k].name;
    m.plane = true;
    for (size_t i = 0; i < planar->samples().size(); ++i) {
      const PlaneSample& s = planar->samples()[i];
      if (s.plane != static_cast<int>(k)) continue;
      const Eigen::Vector3d x = planar->EndPoint(after, s.q);
      m.samples.push_back(first + static_cast<int>(i));
      m.place_m.push_back({u.dot(x), v.dot(x)});
      m.before_m.push_back(planar->Predicted(before, s)[0] - s.distance_m);
      m.after_m.push_back(planar->Predicted(after, s)[0] - s.distance_m);
    }
    if (!m.samples.empty()) out->push_back(std::move(m));
  }
}

}  // namespace

double OutlierThreshold(int dimension) {
  static const double kChi2_999[] = {0, 10.828, 13.816, 16.266, 18.467, 20.515, 22.458};
  if (dimension >= 1 && dimension <= 6) return std::sqrt(kChi2_999[dimension]);
  return std::sqrt(ChiSquareQuantile(dimension, 0.999));
}

OutlierList JudgeOutliers(const CalibrationProblem& job, const std::vector<SampleResidual>& residuals) {
  OutlierList out;
  for (size_t i = 0; i < residuals.size(); ++i) {
    if (residuals[i].dimension > 0 && residuals[i].whitened > OutlierThreshold(residuals[i].dimension)) {
      out.judged.push_back(i);
    }
  }
  std::sort(out.judged.begin(), out.judged.end(), [&](size_t a, size_t b) {
    return residuals[a].whitened > residuals[b].whitened;
  });
  for (size_t d = 0; d < job.datasets.size(); ++d) {
    const nlohmann::json& m = job.datasets[d].metadata;
    if (!m.contains("simulation") || !m["simulation"].is_object() || !m["simulation"].contains("outliers")) continue;
    out.known = true;
    for (const nlohmann::json& k : m["simulation"]["outliers"]) {
      ++out.known_count;
      for (size_t i : out.judged) out.found += residuals[i].dataset == static_cast<int>(d) && residuals[i].sample == k;
    }
  }
  return out;
}

Misfit JudgeMisfit(const CovarianceReport& cov) {
  Misfit m;
  if (!cov.ok || cov.scaled) return m;
  m.variance_factor = cov.variance_factor;
  m.kind = m.variance_factor > kMisfitAbove ? Misfit::kTooLarge
           : m.variance_factor < kMisfitBelow ? Misfit::kTooSmall
                                               : Misfit::kNone;
  return m;
}

CoordinateTable::CoordinateTable(const CalibrationProblem& problem, const TrialResult& trial)
    : coords(Coordinates(problem.layout)) {
  const ParameterValues& nom = problem.initial;
  nominal = CoordinateValues(problem.layout, nom, nom);
  initial = CoordinateValues(problem.layout, trial.initial, nom);
  final = CoordinateValues(problem.layout, trial.final, nom);
  if (const std::optional<ParameterValues> t = TruthValues(problem)) truth = CoordinateValues(problem.layout, *t, nom);
}

RunFindings ComputeFindings(const CalibrationProblem& job, const AnalyzedRun& run, const ValidationResult* validation) {
  const TrialResult& best = run.run.trials[run.run.best];
  RunFindings f;
  f.residuals = PerSampleResiduals(job, best.initial, best.final);
  f.contributions = DatasetContributions(job, best.final, job.parameters, run.at_solution.identifiability);
  AddTruthEquivalents(job, run, &f);
  if (validation) f.validation = *validation;
  std::string workspace_source = job.workspace_source;
  std::vector<std::vector<double>> workspace = job.workspace_configurations;
  if (workspace.empty()) workspace = WorkspaceConfigurations(job, &workspace_source);
  f.frames = AnalyzeFrameAccuracy(job, run, workspace, workspace_source);
  f.coordinates = CoordinateTable(job, best);
  f.truth_check = CheckAgainstTruth(f.coordinates, f.truth_equivalent, run.at_solution.covariance);
  const CoordinateTable& table = f.coordinates;
  for (size_t k = 0; k < table.coords.size(); ++k) {
    const Coordinate& c = table.coords[k];
    if (!job.parameters.free[c.block][c.index] || !run.run.observed[c.block][c.index]) continue;
    const std::string note = ImplausibleNote(job, run.at_solution.identifiability, c, table.nominal[k], table.final[k]);
    if (!note.empty()) f.implausible.emplace_back(c.name, note);
  }
  f.plausibility = CheckPlausibility(job, run, f.implausible);
  f.outliers = JudgeOutliers(job, f.residuals);
  f.misfit = JudgeMisfit(run.at_solution.covariance);
  f.regions = ResidualsByRegion(job, best.final, run.solved_set);
  if (const std::optional<ParameterValues> truth = TruthValues(job)) {
    f.regions_truth = ResidualsByRegion(job, *truth, run.solved_set);
  }
  f.places = SamplePlaces(job, best.final);
  f.leverage = SampleLeverage(run.at_solution.identifiability);
  f.workspace = PredictMeasuredFrames(job, run, f.frames, workspace);
  int first = 0;
  for (int d = 0; d < static_cast<int>(job.datasets.size()); ++d) {
    AddSkinPatches(job, d, first, f.residuals, &f.surfaces);
    AddPlanes(job, d, first, best, &f.surfaces);
    first += job.datasets[d].builder->num_samples();
  }
  return f;
}

}  // namespace calib
