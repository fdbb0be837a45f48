#include "calib/analysis/findings.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "calib/analysis/monte_carlo.h"
#include "models/base/format.h"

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
  return f;
}

}  // namespace calib
