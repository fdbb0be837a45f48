#include "calib/report/output.h"

#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <limits>
#include <map>
#include <sstream>

#include "calib/analysis/monte_carlo.h"
#include "calib/report/svg.h"
#include "datasets/io/csv.h"
#include "datasets/io/input_files.h"
#include "datasets/io/json_reader.h"
#include "datasets/io/robot_io.h"
#include "datasets/io/urdf_io.h"
#include "models/dh_conversion.h"

namespace calib {
namespace {

nlohmann::json MetricsJson(const CalibrationProblem& problem, const Metrics& m) {
  nlohmann::json j = ToJson(m.all);
  nlohmann::json per = nlohmann::json::object();
  for (size_t d = 0; d < m.per_dataset.size(); ++d) {
    per[problem.datasets[d].spec.name] = ToJson(m.per_dataset[d]);
  }
  j["per_dataset"] = per;
  if (m.has_held_out) j["held_out"] = ToJson(m.held_out);
  if (m.has_truth) {
    j["parameter_error"] = {{"length_rms_m", m.length_error_rms_m}, {"angle_rms_rad", m.angle_error_rms_rad}};
  }
  return j;
}

std::string Fmt(const char* format, double x) {
  char buf[64];
  std::snprintf(buf, sizeof buf, format, x);
  return buf;
}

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

// Every coordinate's values in the convention of CoordinateValues(., nominal):
// plain values as they are, rotations and directions relative to the nominal.
struct CoordinateTable {
  std::vector<Coordinate> coords;
  std::vector<double> nominal, initial, final, truth;
  CoordinateTable(const CalibrationProblem& problem, const TrialResult& trial) : coords(Coordinates(problem.layout)) {
    const ParameterValues& nom = problem.initial;
    nominal = CoordinateValues(problem.layout, nom, nom);
    initial = CoordinateValues(problem.layout, trial.initial, nom);
    final = CoordinateValues(problem.layout, trial.final, nom);
    if (const std::optional<ParameterValues> t = TruthValues(problem))
      truth = CoordinateValues(problem.layout, *t, nom);
  }
};

// Limits past which an estimate is flagged as implausible: a change from
// nominal beyond physical sense, or beyond this many prior sigmas.
constexpr double kImplausibleLengthM = 0.1;
constexpr double kImplausibleAngleRad = 0.5;
constexpr double kImplausiblePriorSigmas = 5.0;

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

// Standard deviation of each covariance parameter by name.
std::map<std::string, double> StdByName(const CovarianceReport& cov) {
  std::map<std::string, double> out;
  if (!cov.ok) return out;
  for (size_t i = 0; i < cov.parameters.size(); ++i) out[cov.parameters[i]] = cov.std[i];
  return out;
}

// (estimate - truth-equivalent) / std over the identifiable set: about 1
// rms when the model can represent the truth and the noise is as stated.
struct TruthCheck {
  double z_sum = 0, z_max = 0;
  int count = 0, beyond_3 = 0;
};

nlohmann::json ParametersJson(const CalibrationProblem& job,
                              const AnalyzedRun& analyzed,
                              const std::map<std::string, double>& truth_eq,
                              TruthCheck* check) {
  const RunResult& result = analyzed.run;
  const std::map<std::string, double> std_by_name = StdByName(analyzed.at_solution.covariance);
  const bool truth = TruthValues(job).has_value();
  nlohmann::json params = nlohmann::json::array();
  const CoordinateTable table(job, result.trials[result.best]);
  for (size_t k = 0; k < table.coords.size(); ++k) {
    const Coordinate& c = table.coords[k];
    nlohmann::json p = {{"name", c.name},
                        {"unit", c.length ? "m" : "rad"},
                        {"nominal", table.nominal[k]},
                        {"initial", table.initial[k]},
                        {"final", table.final[k]},
                        {"free", job.parameters.free[c.block][c.index]},
                        {"estimated", analyzed.solved_set.free[c.block][c.index] && result.observed[c.block][c.index]},
                        {"observed", result.observed[c.block][c.index]}};
    if (c.on_manifold)
      p["convention"] = "tangent coordinates relative to the nominal (a rotation: its rotation vector)";
    if (truth) p["truth"] = table.truth[k];
    auto sd = std_by_name.find(c.name);
    if (sd != std_by_name.end()) p["std"] = sd->second;
    auto eq = truth_eq.find(c.name);
    if (eq != truth_eq.end()) {
      p["truth_equivalent"] = eq->second;
      if (sd != std_by_name.end() && sd->second > 0) {
        const double z = (table.final[k] - eq->second) / sd->second;
        p["z_score"] = z;
        check->beyond_3 += std::abs(z) > 3;
        check->z_sum += z * z;
        check->z_max = std::max(check->z_max, std::abs(z));
        ++check->count;
      }
    }
    params.push_back(p);
  }
  return params;
}

nlohmann::json TrialsJson(const CalibrationProblem& job, const AnalyzedRun& analyzed) {
  const RunResult& result = analyzed.run;
  nlohmann::json trials = nlohmann::json::array();
  for (size_t t = 0; t < result.trials.size(); ++t) {
    const TrialResult& r = result.trials[t];
    nlohmann::json finals = nlohmann::json::object();
    const CoordinateTable trial_table(job, r);
    for (size_t k = 0; k < trial_table.coords.size(); ++k) {
      const Coordinate& c = trial_table.coords[k];
      if (analyzed.solved_set.free[c.block][c.index] && result.observed[c.block][c.index]) {
        finals[c.name] = trial_table.final[k];
      }
    }
    trials.push_back({{"index", t},
                      {"final_parameters", finals},
                      {"before", MetricsJson(job, r.before)},
                      {"after", MetricsJson(job, r.after)},
                      {"initial_cost", r.initial_cost},
                      {"final_cost", r.final_cost},
                      {"iterations", r.iterations},
                      {"termination", r.termination},
                      {"converged", r.converged},
                      {"variance_factor", r.variance_factor},
                      {"diagnosis", r.diagnosis},
                      {"time_s", r.time_s}});
  }
  return trials;
}

nlohmann::json SolverJson(const CalibrationProblem& job, const RunResult& result) {
  const TrialResult& best = result.trials[result.best];
  return {{"iterations", best.iterations},
          {"termination", best.termination},
          {"message", best.message},
          {"variance_factor", best.variance_factor},
          {"diagnosis", best.diagnosis},
          {"time_s", best.time_s},
          {"initial_cost", best.initial_cost},
          {"final_cost", best.final_cost},
          {"num_residuals", result.num_residuals},
          {"num_free_parameters", job.parameters.NumFree()},
          {"linear_solver", job.solver.linear_solver},
          {"trust_region_strategy", job.solver.trust_region_strategy}};
}

nlohmann::json DatasetsJson(const CalibrationProblem& job) {
  nlohmann::json datasets = nlohmann::json::array();
  for (const Dataset& ds : job.datasets) {
    const ProblemBuilder& b = *ds.builder;
    nlohmann::json path = nlohmann::json::array();
    for (const PathJoint& pj : b.path()) {
      path.push_back({{"joint", job.model->joints[pj.joint].name}, {"reversed", pj.reversed}});
    }
    datasets.push_back({{"name", ds.spec.name},
                        {"kind", b.kind()},
                        {"path", ds.spec.path.string()},
                        {"samples", b.num_samples()},
                        {"sigma_m", b.equivalent_sigma_m()},
                        {"loss", ds.spec.loss.type},
                        {"chain", path},
                        {"metadata", ds.metadata}});
  }
  return datasets;
}

// The summary only: identifiability.json holds the full analysis.
nlohmann::json IdentifiabilitySummaryJson(const AnalyzedRun& analyzed) {
  const Identifiability& id = analyzed.at_solution.identifiability;
  nlohmann::json dependent = nlohmann::json::array();
  for (const DependentParameter& d : id.dependents) dependent.push_back(d.name);
  return {{"num_parameters", id.columns.size()},
          {"rank", id.rank},
          {"rank_deficient", id.rank < static_cast<int>(id.columns.size())},
          {"dependent", dependent},
          {"auto_fixed", analyzed.auto_fixed},
          {"file", "identifiability.json"}};
}

}  // namespace

namespace {

// |W r| above which a sample of `dimension` residuals is judged an outlier:
// the 1-in-1000 level of sqrt(chi^2_dimension) under the stated noise.
double OutlierThreshold(int dimension) {
  static const double kChi2_999[] = {0, 10.828, 13.816, 16.266, 18.467, 20.515, 22.458};
  if (dimension >= 1 && dimension <= 6) return std::sqrt(kChi2_999[dimension]);
  return std::sqrt(ChiSquareQuantile(dimension, 0.999));
}

struct OutlierList {
  std::vector<size_t> judged;  // indices into the residuals, largest first
  // Simulated data name their wrong samples (dataset metadata simulation.outliers).
  bool known = false;
  int known_count = 0, found = 0;
};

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

nlohmann::json OutliersJson(const CalibrationProblem& job, const std::vector<SampleResidual>& residuals) {
  const OutlierList o = JudgeOutliers(job, residuals);
  nlohmann::json samples = nlohmann::json::array();
  for (size_t i : o.judged) {
    const SampleResidual& s = residuals[i];
    samples.push_back({{"dataset", job.datasets[s.dataset].spec.name},
                       {"sample", s.sample},
                       {"whitened_norm", s.whitened},
                       {"threshold", OutlierThreshold(s.dimension)}});
  }
  nlohmann::json out = {{"rule", "whitened norm above the 0.999 quantile of sqrt(chi^2) with the sample's dimension"},
                        {"count", o.judged.size()},
                        {"samples", samples}};
  if (o.known)
    out["simulated"] = {
        {"outliers", o.known_count}, {"found", o.found}, {"false_alarms", static_cast<int>(o.judged.size()) - o.found}};
  return out;
}

void AddOutliers(Report* r, const CalibrationProblem& job, const std::vector<SampleResidual>& residuals) {
  const OutlierList o = JudgeOutliers(job, residuals);
  r->Heading(1, "Samples judged outliers");
  std::string text = std::to_string(o.judged.size()) + " of " + std::to_string(residuals.size()) +
                     " samples lie beyond the 1-in-1000 level of their stated noise after the fit (|W r| above " +
                     Fmt("%.2f", OutlierThreshold(3)) + " for a point, " + Fmt("%.2f", OutlierThreshold(1)) +
                     " for a plane): under the stated noise about " + Fmt("%.1f", 0.001 * residuals.size()) +
                     " would by chance.";
  if (o.known) {
    text += " The simulation made " + std::to_string(o.known_count) + " wrong samples: " + std::to_string(o.found) +
            " are among these, " + std::to_string(static_cast<int>(o.judged.size()) - o.found) + " are not.";
  }
  r->Paragraph(text + " A robust loss (solver.loss huber or cauchy) keeps them from pulling the fit.");
  std::vector<std::vector<std::string>> rows;
  for (size_t k = 0; k < std::min<size_t>(20, o.judged.size()); ++k) {
    const SampleResidual& s = residuals[o.judged[k]];
    rows.push_back({job.datasets[s.dataset].spec.name,
                    std::to_string(s.sample),
                    Fmt("%.5f", s.after_m),
                    Fmt("%.2f", s.whitened),
                    "|W r| " + Fmt("%.1f", s.whitened / OutlierThreshold(s.dimension)) + "x the 0.999 level"});
  }
  if (!rows.empty()) r->Table({"dataset", "sample", "error after [m]", "whitened norm", "why"}, rows);
}

}  // namespace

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
  const CoordinateTable table(job, best);
  for (size_t k = 0; k < table.coords.size(); ++k) {
    const Coordinate& c = table.coords[k];
    if (!job.parameters.free[c.block][c.index] || !run.run.observed[c.block][c.index]) continue;
    const std::string note = ImplausibleNote(job, run.at_solution.identifiability, c, table.nominal[k], table.final[k]);
    if (!note.empty()) f.implausible.emplace_back(c.name, note);
  }
  f.plausibility = CheckPlausibility(job, run, f.implausible);
  f.regions = ResidualsByRegion(job, best.final, run.solved_set);
  if (const std::optional<ParameterValues> truth = TruthValues(job)) {
    f.regions_truth = ResidualsByRegion(job, *truth, run.solved_set);
  }
  return f;
}

namespace {

nlohmann::json RegionsJson(const std::vector<RegionResidual>& regions) {
  nlohmann::json out = nlohmann::json::array();
  for (const RegionResidual& g : regions) {
    out.push_back({{"dataset", g.dataset},
                   {"region", g.region},
                   {"samples", g.samples},
                   {"mean_m", {g.mean_m[0], g.mean_m[1], g.mean_m[2]}},
                   {"standard_error_m", {g.standard_error_m[0], g.standard_error_m[1], g.standard_error_m[2]}},
                   {"max_abs_z", g.max_abs_z}});
  }
  return out;
}

// The table and plot of the residuals by region; nothing without regions.
void AddRegionSection(Report* r, const RunFindings& f, const ReportPlots& plots) {
  if (f.regions.empty()) return;
  r->Heading(2, "Residuals by region of the skin");
  r->Paragraph(
      "Each patch cut into five stretches along its length; per stretch the mean residual (modelled − measured) "
      "along the patch, across it and along its normal, ± its standard error, in µm. A mean many standard "
      "errors from zero is a bias the noise model does not carry (near a patch's end the activated taxels' mean "
      "is pulled inwards) or a model error local to that part of the workspace." +
      std::string(f.regions_truth.empty() ? ""
                                          : " \"vs truth\": the true robot's residuals, the skin's own bias "
                                            "whatever the fit did."));
  std::map<std::string, const RegionResidual*> truth;
  for (const RegionResidual& g : f.regions_truth) truth[g.dataset + "/" + g.region] = &g;
  auto cell = [](const RegionResidual& g, int k) {
    char buf[64];
    std::snprintf(buf, sizeof buf, "%+.0f ± %.0f", g.mean_m[k] * 1e6, g.standard_error_m[k] * 1e6);
    return std::string(buf);
  };
  std::vector<std::vector<std::string>> rows;
  for (const RegionResidual& g : f.regions) {
    std::vector<std::string> row = {g.dataset + ": " + g.region, std::to_string(g.samples), cell(g, 0), cell(g, 1),
                                    cell(g, 2), Fmt("%.1f", g.max_abs_z)};
    if (!f.regions_truth.empty()) {
      auto t = truth.find(g.dataset + "/" + g.region);
      row.push_back(t == truth.end() ? "–" : cell(*t->second, 0) + " / " + cell(*t->second, 2));
    }
    rows.push_back(row);
  }
  std::vector<std::string> header = {"region", "samples", "along", "across", "normal", "largest |z|"};
  if (!f.regions_truth.empty()) header.push_back("vs truth: along / normal");
  r->Table(header, rows);
  for (const std::string& file : plots.files) {
    if (file == "plots/region_bias.svg") r->Image("plot-region-bias", file, "mean residual by region of the skin");
  }
}

}  // namespace

namespace {

nlohmann::json HeldOutJson(const HeldOutStats& h) {
  nlohmann::json j = {{"dataset", h.dataset},
                      {"samples", h.samples},
                      {"rms_m", h.rms_m},
                      {"mean_m", h.mean_m},
                      {"predicted_samples", h.predicted_samples},
                      {"own_refitted", h.own_refitted}};
  j["predicted_rms_m"] = std::isfinite(h.predicted_rms_m) ? nlohmann::json(h.predicted_rms_m) : nlohmann::json();
  return j;
}

nlohmann::json ValidationJson(const ValidationResult& v) {
  nlohmann::json j = {{"method", v.options.method}, {"seed", v.options.seed}, {"fits", v.fits}};
  if (v.options.method == "split") {
    j["fraction"] = v.options.fraction;
  } else {
    j["folds"] = v.options.folds;
  }
  j["datasets"] = nlohmann::json::array();
  for (const HeldOutStats& h : v.datasets) j["datasets"].push_back(HeldOutJson(h));
  j["all"] = HeldOutJson(v.all);
  return j;
}

void AddValidation(Report* r, const ValidationResult& v) {
  r->Heading(1, "Held-out validation");
  const std::string how =
      v.options.method == "split"
          ? "A split held back " + Fmt("%.0f", 100 * v.options.fraction) + " % of every dataset's samples (seed " +
                std::to_string(v.options.seed) + ") and refitted on the rest"
          : std::to_string(v.options.folds) + "-fold cross-validation (seed " + std::to_string(v.options.seed) +
                "): every sample predicted by the refit that did not see it";
  r->Paragraph(how +
               "; the calibrated model above is fit to every sample. Predicted: the refit's covariance carried to "
               "the held-out samples, sqrt(mean [tr Σ + tr(J C Jᵀ)]) (3σ̂² + the parameters' share for a point); a "
               "measured error far above it says the model does not carry to new configurations (a misfit, or "
               "noise larger than stated).");
  std::vector<std::vector<std::string>> rows;
  auto row = [&](const HeldOutStats& h) {
    rows.push_back({h.dataset,
                    std::to_string(h.samples),
                    Fmt("%.3f", 1e3 * h.rms_m),
                    std::isfinite(h.predicted_rms_m) ? Fmt("%.3f", 1e3 * h.predicted_rms_m) : "–",
                    std::isfinite(h.predicted_rms_m) ? Fmt("%.2f", h.rms_m / h.predicted_rms_m) : "–",
                    Fmt("%.3f", 1e3 * h.mean_m),
                    h.own_refitted > 0 ? std::to_string(h.own_refitted) : "0"});
  };
  for (const HeldOutStats& h : v.datasets) row(h);
  if (v.datasets.size() > 1) row(v.all);
  r->Table({"dataset",
            "held-out samples",
            "rms [mm]",
            "predicted rms [mm]",
            "measured / predicted",
            "mean [mm]",
            "own values refitted"},
           rows);
  r->Paragraph(
      "Own values refitted: a dataset's own unknowns (a contact point, a plane) that no refit sample read, fitted "
      "on the held-out samples with the robot held; the samples that read them have no prediction.");
}

}  // namespace

nlohmann::json ResultJson(const CalibrationProblem& job, const AnalyzedRun& analyzed, const RunFindings& findings) {
  const std::vector<SampleResidual>& residuals = findings.residuals;
  const RunResult& result = analyzed.run;
  const TrialResult& best = result.trials[result.best];
  nlohmann::json out;
  out["job"] = {{"name", job.name}, {"file", job.file.string()}, {"robot", job.robot_file.string()}};
  if (!job.initial_guesses.empty()) out["initial_guesses"] = job.initial_guesses;
  TruthCheck check;
  out["parameters"] = ParametersJson(job, analyzed, findings.truth_equivalent, &check);
  out["metrics"] = {{"before", MetricsJson(job, best.before)}, {"after", MetricsJson(job, best.after)}};
  if (check.count > 0) {
    out["metrics"]["truth_check"] = {{"count", check.count},
                                     {"z_rms", std::sqrt(check.z_sum / check.count)},
                                     {"z_max_abs", check.z_max},
                                     {"beyond_3_sigma", check.beyond_3}};
    if (findings.model_error_rms_m) out["metrics"]["truth_check"]["model_error_rms_m"] = *findings.model_error_rms_m;
  }
  if (!findings.regions.empty()) {
    out["residuals_by_region"] = {{"components", {"along", "across", "normal"}},
                                  {"sign", "modelled - measured, metres"},
                                  {"after", RegionsJson(findings.regions)}};
    if (!findings.regions_truth.empty()) out["residuals_by_region"]["truth"] = RegionsJson(findings.regions_truth);
  }
  if (analyzed.bias) {
    const BiasEstimate& b = *analyzed.bias;
    nlohmann::json values = nlohmann::json::array();
    for (size_t k = 0; k < b.parameters.size(); ++k) {
      values.push_back({{"name", b.parameters[k]}, {"bias", b.bias[k]}, {"standard_error", b.standard_error[k]}});
    }
    out["bias_correction"] = {{"method", "parametric bootstrap: datasets redrawn from the estimate, solved again"},
                              {"draws", b.draws},
                              {"converged", b.converged},
                              {"seed", b.seed},
                              {"values", values}};
  }
  nlohmann::json contributions = nlohmann::json::array();
  for (const DatasetContribution& c : findings.contributions) {
    auto finite = [](double x) { return std::isfinite(x) ? nlohmann::json(x) : nlohmann::json("inf"); };
    contributions.push_back({{"name", c.name},
                             {"samples", c.samples},
                             {"rank_without", c.rank_without},
                             {"O1_without", c.O1_without},
                             {"volume_ratio", finite(c.volume_ratio)},
                             {"volume_ratio_per_parameter", finite(c.volume_ratio_per_parameter)}});
  }
  if (!contributions.empty()) out["dataset_contributions"] = contributions;
  out["outliers"] = OutliersJson(job, residuals);
  if (!findings.implausible.empty()) {
    nlohmann::json implausible = nlohmann::json::array();
    for (const auto& [name, note] : findings.implausible) implausible.push_back(note);
    out["implausible_estimates"] = implausible;
  }
  if (findings.validation) out["validation"] = ValidationJson(*findings.validation);
  out["frame_accuracy"] = FrameAccuracyJson(findings.frames);
  out["plausibility"] = {{"ok", findings.plausibility.ok()},
                         {"accepted", findings.plausibility.accepted},
                         {"reasons", findings.plausibility.reasons},
                         {"robot_reach_m", findings.plausibility.reach_m}};
  out["trials"] = TrialsJson(job, analyzed);
  out["best_trial"] = result.best;
  out["solver"] = SolverJson(job, result);
  out["datasets"] = DatasetsJson(job);
  out["identifiability"] = IdentifiabilitySummaryJson(analyzed);
  out["perturbation"] = {
      {"fraction", job.perturbation.fraction}, {"trials", job.perturbation.trials}, {"seed", job.perturbation.seed}};
  return out;
}

namespace {

void AddRankSummary(Report* r, const Identifiability& id, const ReportPlots& plots) {
  r->Heading(1, "Identifiability");
  r->Paragraph(std::to_string(id.columns.size()) + " free parameters read by the data, rank " +
               std::to_string(id.rank) +
               (id.rank_decided_at == "here" ? std::string()
                                             : " (decided once for the job, at the " + id.rank_decided_at + ")") +
               " (tolerance " + Fmt("%.0e", id.relative_tolerance) + " × σ1, " + id.scaling + " scaling), " +
               std::to_string(id.num_poses) + " poses, " + std::to_string(id.num_residuals) + " residuals.");
  if (id.rank < static_cast<int>(id.columns.size())) {
    r->Paragraph("Rank-deficient: " + std::to_string(id.columns.size() - id.rank) +
                     " combination(s) of the free parameters are not seen by the data.",
                 true);
  }
  const ObservabilityIndices& a = id.observability;
  const ObservabilityIndices& b = id.observability_base;
  r->Table({"index", "all free parameters", "identifiable set", "formula"},
           {{"O1", Fmt("%.4g", a.O1), Fmt("%.4g", b.O1), "(σ1…σL)^(1/L)/√m, m = poses (D-optimality)"},
            {"O2", Fmt("%.4g", a.O2), Fmt("%.4g", b.O2), "σL/σ1 (inverse condition number)"},
            {"O3", Fmt("%.4g", a.O3), Fmt("%.4g", b.O3), "σL (E-optimality)"},
            {"O4", Fmt("%.4g", a.O4), Fmt("%.4g", b.O4), "σL²/σ1 (noise amplification)"},
            {"O5", Fmt("%.4g", a.O5), Fmt("%.4g", b.O5), "1/Σ(1/σi)"}});
  r->Paragraph("σ are the singular values of the whitened, column-scaled identification Jacobian (not of JᵀJ).");
  for (const std::string& f : plots.files) {
    if (f == "plots/singular_values.svg") r->Image("plot-singular-values", f, "singular value spectrum");
  }
}

void AddCombinations(Report* r, const Identifiability& id, const std::vector<std::string>& auto_fixed) {
  if (!id.unidentifiable.empty()) {
    r->Heading(2, "Not identifiable");
    std::vector<std::string> items;
    for (const Combination& c : id.unidentifiable) items.push_back(c.words);
    r->List(items);
  }
  if (!id.weakly_identifiable.empty()) {
    r->Heading(2, "Weakly identifiable (σ/σ1 below the threshold)");
    std::vector<std::string> items;
    for (const Combination& c : id.weakly_identifiable)
      items.push_back("σ = " + Fmt("%.3g", c.singular_value) + ": " + c.words);
    r->List(items);
  }
  if (!id.dependents.empty()) {
    r->Heading(2, "Base parameter set");
    std::vector<std::vector<std::string>> rows;
    for (const DependentParameter& d : id.dependents) {
      std::string expr;
      for (const Term& t : d.expression) expr += (expr.empty() ? "" : " ") + Fmt("%+.4g", t.coefficient) + "·" + t.name;
      rows.push_back({d.name, expr.empty() ? "(no effect at all)" : expr});
    }
    r->Paragraph(std::to_string(id.base.size()) +
                 " identifiable parameters (pivoted QR); each dependent one acts on the "
                 "data like this combination of them:");
    r->Table({"dependent", "acts like"}, rows);
  }
  if (!auto_fixed.empty()) {
    std::string list;
    for (const std::string& s : auto_fixed) list += " " + s;
    r->Paragraph(
        "Fixed before the solve (identifiability.auto_fix), because the data cannot separate them from the "
        "identifiable set:" +
        list);
  }
}

void AddCovarianceSummary(Report* r, const CovarianceReport& cov, const ReportPlots& plots) {
  r->Heading(2, "Covariance of the identifiable parameters");
  if (!cov.ok) {
    r->Paragraph(cov.message, true);
    return;
  }
  r->Paragraph(
      (cov.conditional_on.empty()
           ? std::string()
           : "Conditional on the " + std::to_string(cov.conditional_on.size()) + " dependent value(s) held fixed. ") +
      "Variance factor 2·cost/(m − n) = " + Fmt("%.3f", cov.variance_factor) +
      (cov.scaled ? " (noise not stated: the covariance is scaled by it)" : " (noise stated: about 1 expected)") +
      ". Predicted end-effector position std over the samples: mean " + Fmt("%.2e", cov.position_std_mean_m) +
      " m, max " + Fmt("%.2e", cov.position_std_max_m) + " m.");
  for (const std::string& f : plots.files) {
    if (f == "plots/correlation.svg") r->Image("plot-correlation", f, "correlation matrix");
  }
}

void AddIdentifiabilitySection(Report* r,
                               const Identifiability& id,
                               const CovarianceReport& cov,
                               const std::vector<std::string>& auto_fixed,
                               const ReportPlots& plots) {
  AddRankSummary(r, id, plots);
  AddCombinations(r, id, auto_fixed);
  AddCovarianceSummary(r, cov, plots);
}

void AddPlotNote(Report* r, const ReportPlots& plots) {
  if (!plots.note.empty()) r->Paragraph(plots.note, true);
}

nlohmann::json PlotData(const Identifiability& id, const CovarianceReport& cov, nlohmann::json errors) {
  nlohmann::json data;
  data["errors"] = std::move(errors);
  data["singular_values"] =
      std::vector<double>(id.singular_values.data(), id.singular_values.data() + id.singular_values.size());
  data["tolerance"] = id.absolute_tolerance;
  data["rank"] = id.rank;
  if (cov.ok) {
    nlohmann::json m = nlohmann::json::array();
    for (int i = 0; i < cov.correlation.rows(); ++i) {
      std::vector<double> row(cov.correlation.cols());
      for (int k = 0; k < cov.correlation.cols(); ++k) row[k] = cov.correlation(i, k);
      m.push_back(row);
    }
    data["correlation"] = {{"names", cov.parameters}, {"matrix", m}};
  }
  return data;
}

std::vector<double> Millimetres(std::vector<double> v) {
  for (double& x : v) x *= 1e3;
  return v;
}

}  // namespace

DisplayUnit LengthUnit(double largest_m) {
  if (largest_m < 1e-3) return {"µm", 1e6, "%.2f"};
  if (largest_m < 1.0) return {"mm", 1e3, "%.4f"};
  return {"m", 1.0, "%.6f"};
}

DisplayUnit AngleUnit(double largest_rad) {
  if (largest_rad < 0.01) return {"mrad", 1e3, "%.4f"};
  return {"deg", 180.0 / M_PI, "%.4f"};
}

namespace {

std::string In(const DisplayUnit& u, double x) { return Fmt(u.format, x * u.scale); }

std::vector<std::string> StatsRow(const std::string& name, const ErrorStats& s, const DisplayUnit& u) {
  return {name, In(u, s.mean_m), In(u, s.rms_m), In(u, s.median_m), In(u, s.max_m)};
}

// One unit for a table of error statistics: the one that fits the smallest
// mean shown (the after-calibration figures are what people read).
DisplayUnit ErrorUnit(const std::vector<const ErrorStats*>& stats) {
  double smallest = std::numeric_limits<double>::infinity();
  for (const ErrorStats* s : stats) {
    if (s->count > 0) smallest = std::min(smallest, std::max(s->mean_m, 1e-12));
  }
  return LengthUnit(std::isfinite(smallest) ? smallest : 1.0);
}

void AddErrorSection(Report* r, const TrialResult& best, const ReportPlots& plots) {
  std::vector<const ErrorStats*> all = {&best.before.all, &best.after.all};
  if (best.after.has_held_out) {
    all.push_back(&best.before.held_out);
    all.push_back(&best.after.held_out);
  }
  const DisplayUnit u = ErrorUnit(all);
  r->Heading(1, std::string("End-effector error [") + u.name + "]");
  std::vector<std::vector<std::string>> rows = {StatsRow("samples, before", best.before.all, u),
                                                StatsRow("samples, after", best.after.all, u)};
  if (best.after.has_held_out) {
    rows.push_back(StatsRow("held-out vs truth, before", best.before.held_out, u));
    rows.push_back(StatsRow("held-out vs truth, after", best.after.held_out, u));
  }
  r->Table({"set", "mean", "rms", "median", "max"}, rows);
  for (const std::string& f : plots.files) {
    if (f == "plots/errors.svg") r->Image("plot-errors", f, "per-sample error histogram before and after");
  }
}

void AddStartsSection(Report* r, const RunResult& result) {
  if (result.trials.size() <= 1) return;
  r->Heading(1, "Starts");
  std::vector<std::vector<std::string>> rows;
  for (size_t t = 0; t < result.trials.size(); ++t) {
    const TrialResult& tr = result.trials[t];
    rows.push_back({std::to_string(t + 1),
                    Fmt("%.5f", tr.before.all.mean_m),
                    Fmt("%.5f", tr.after.all.mean_m),
                    tr.termination,
                    std::to_string(tr.iterations)});
  }
  r->Table({"start", "before mean [m]", "after mean [m]", "termination", "iterations"}, rows);
}

struct ParameterTables {
  std::vector<std::vector<std::string>> lengths, angles;
  DisplayUnit length_unit{"m", 1, "%.6f"}, angle_unit{"rad", 1, "%.5f"};
  std::vector<std::string> implausible;  // one line per flagged estimate
};

// Rows per value that is free and read by a dataset, lengths and angles
// apart, each table in the unit that fits its changes and stds; the truth
// columns only when a dataset has a truth.
ParameterTables ParameterRows(const CalibrationProblem& job,
                              const AnalyzedRun& analyzed,
                              const RunFindings& findings,
                              bool truth) {
  const std::map<std::string, double>& truth_eq = findings.truth_equivalent;
  const std::map<std::string, std::string> flags(findings.implausible.begin(), findings.implausible.end());
  const RunResult& result = analyzed.run;
  const std::map<std::string, double> std_by_name = StdByName(analyzed.at_solution.covariance);
  ParameterTables out;
  const CoordinateTable table(job, result.trials[result.best]);
  std::vector<size_t> shown;
  double largest_length = 0, largest_angle = 0;
  for (size_t k = 0; k < table.coords.size(); ++k) {
    const Coordinate& c = table.coords[k];
    if (!job.parameters.free[c.block][c.index] || !result.observed[c.block][c.index]) continue;
    shown.push_back(k);
    double m = std::abs(table.final[k] - table.nominal[k]);
    auto sd = std_by_name.find(c.name);
    if (sd != std_by_name.end()) m = std::max(m, sd->second);
    (c.length ? largest_length : largest_angle) = std::max(c.length ? largest_length : largest_angle, m);
  }
  out.length_unit = LengthUnit(std::max(largest_length, 1e-9));
  out.angle_unit = AngleUnit(std::max(largest_angle, 1e-9));
  for (size_t k : shown) {
    const Coordinate& c = table.coords[k];
    const DisplayUnit& u = c.length ? out.length_unit : out.angle_unit;
    std::string estimate = In(u, table.final[k]);
    auto sd = std_by_name.find(c.name);
    if (sd != std_by_name.end()) {
      estimate += " ± " + In(u, sd->second);
    } else {
      estimate += analyzed.solved_set.free[c.block][c.index] ? " (not identifiable)" : " (fixed: dependent)";
    }
    const double change = table.final[k] - table.nominal[k];
    const auto flagged = flags.find(c.name);
    const std::string flag = flagged == flags.end() ? std::string() : flagged->second;
    if (!flag.empty()) out.implausible.push_back(flag);
    std::vector<std::string> row = {c.name + (flag.empty() ? "" : " ⚠"),
                                    In(u, table.nominal[k]),
                                    In(u, table.initial[k]),
                                    estimate,
                                    (change >= 0 ? "+" : "") + In(u, change)};
    if (truth) {
      row.push_back(In(u, table.truth[k]));
      auto eq = truth_eq.find(c.name);
      row.push_back(eq == truth_eq.end() ? std::string("-") : In(u, eq->second));
      row.push_back(eq == truth_eq.end() || sd == std_by_name.end()
                        ? std::string("-")
                        : Fmt("%+.2f", (table.final[k] - eq->second) / sd->second));
    }
    (c.length ? out.lengths : out.angles).push_back(row);
  }
  return out;
}

void AddParameterSection(Report* r,
                         const CalibrationProblem& job,
                         const AnalyzedRun& analyzed,
                         const RunFindings& findings) {
  const bool truth = TruthValues(job).has_value();
  r->Heading(1, "Parameters (free and read by a dataset)");
  const ParameterTables tables = ParameterRows(job, analyzed, findings, truth);
  auto header = [&](const DisplayUnit& u) {
    const std::string unit = std::string(" [") + u.name + "]";
    std::vector<std::string> h = {
        "name", "nominal" + unit, "initial" + unit, "estimate ± std" + unit, "change from nominal" + unit};
    if (truth) {
      h.push_back("truth" + unit);
      h.push_back("truth-equivalent" + unit);
      h.push_back("(estimate − truth-eq.)/std");
    }
    return h;
  };
  if (!tables.lengths.empty()) {
    r->Heading(2, std::string("Lengths [") + tables.length_unit.name + "]");
    r->Table(header(tables.length_unit), tables.lengths);
  }
  if (!tables.angles.empty()) {
    r->Heading(2, std::string("Angles [") + tables.angle_unit.name + "]");
    r->Table(header(tables.angle_unit), tables.angles);
  }
  if (!tables.implausible.empty()) {
    std::string text = "Implausible estimates (⚠: moved more than " + Fmt("%.2g", kImplausibleLengthM) + " m or " +
                       Fmt("%.2g", kImplausibleAngleRad) + " rad from nominal, or more than " +
                       Fmt("%.0f", kImplausiblePriorSigmas) + " prior σ): ";
    for (size_t i = 0; i < tables.implausible.size(); ++i) text += (i ? "; " : "") + tables.implausible[i];
    r->Paragraph(text + ". Hold such values (fixed, a prior or a bound) or add data that sees them.", true);
  }
  r->Paragraph(
      "Each table in the unit that fits its changes and standard deviations; frame rotations (rx, ry, rz) "
      "as the rotation vector relative to the nominal rotation. Standard deviations are those of the "
      "identifiable set (dependent values held fixed); values marked not identifiable moved along "
      "combinations the data cannot see and mean nothing on their own.");
  if (truth) {
    r->Paragraph(
        "The truth-equivalent of a base parameter is what the data can determine of it while the dependent "
        "values sit where they are: the estimate the same job reaches on noise-free data (each measurement "
        "replaced by what the truth predicts at its recorded joint angles), the dependent values held (to "
        "first order truth + Σ β·(dependent truth − dependent value)). Estimates should scatter around it "
        "by their std; a value marked – had no noise-free solution. Values the job holds fixed stay where "
        "they are in that fit too, so a truth that differs there (links not calibrated) shows as the "
        "noise-free fit's error, the model error the estimate carries on top of its noise" +
        (findings.model_error_rms_m ? ": " + Fmt("%.4f", 1e3 * *findings.model_error_rms_m) + " mm rms here." : ".") +
        " It is a bias, which no covariance describes.");
  }
}

}  // namespace

// Several datasets: what each adds to the identifiable set's information.
void AddContributions(Report* r, const Identifiability& id, const std::vector<DatasetContribution>& cs) {
  if (cs.empty()) return;
  r->Heading(1, "What each dataset adds");
  std::vector<std::vector<std::string>> rows;
  for (const DatasetContribution& c : cs) {
    const std::string ratio = std::isfinite(c.volume_ratio) ? Fmt("%.3g", c.volume_ratio) : "∞ (rank falls)";
    const std::string per =
        std::isfinite(c.volume_ratio_per_parameter) ? Fmt("%.3f", c.volume_ratio_per_parameter) : "∞";
    rows.push_back({c.name,
                    std::to_string(c.samples),
                    std::to_string(c.rank_without) + " of " + std::to_string(id.base.size()),
                    Fmt("%.4g", c.O1_without),
                    ratio,
                    per});
  }
  r->Table({"dataset",
            "samples",
            "rank without it",
            "O1 without it",
            "confidence volume without / with",
            "per parameter (n-th root)"},
           rows);
  r->Paragraph("Over the identifiable set of all datasets together (O1 " + Fmt("%.4g", id.observability_base.O1) +
               "), at the solution, with the same column scaling. A volume ratio of V means the identifiable "
               "parameters' joint confidence region is V times larger without the dataset; its n-th root is the "
               "typical growth of one standard deviation.");
}

// The samples farthest from the fit, in units of their stated noise.
void AddWorstSamples(Report* r, const CalibrationProblem& job, const std::vector<SampleResidual>& residuals) {
  if (residuals.empty()) return;
  std::vector<size_t> order(residuals.size());
  for (size_t i = 0; i < order.size(); ++i) order[i] = i;
  std::sort(
      order.begin(), order.end(), [&](size_t a, size_t b) { return residuals[a].whitened > residuals[b].whitened; });
  r->Heading(1, "Worst samples");
  std::vector<std::vector<std::string>> rows;
  for (size_t k = 0; k < std::min<size_t>(10, order.size()); ++k) {
    const SampleResidual& s = residuals[order[k]];
    rows.push_back({job.datasets[s.dataset].spec.name,
                    std::to_string(s.sample),
                    Fmt("%.5f", s.before_m),
                    Fmt("%.5f", s.after_m),
                    Fmt("%.2f", s.whitened)});
  }
  r->Table({"dataset", "sample", "error before [m]", "error after [m]", "whitened norm after"}, rows);
  r->Paragraph(
      "Whitened norm |W r|: the sample's residual in units of its stated noise (for a point, |r|² follows χ² with 3 "
      "degrees of freedom: above 3.4 for 1 sample in 100, above 4.0 for 1 in 1000). Every sample: residuals.csv.");
}

// A variance factor far from 1 with the noise stated: the model does not
// explain the data to their noise, and why that usually is.
std::string MisfitNote(const CovarianceReport& cov) {
  if (!cov.ok || cov.scaled) return {};
  const double vf = cov.variance_factor;
  if (vf > 2.0) {
    return "Model misfit: variance factor " + Fmt("%.2f", vf) + ", the residuals are " + Fmt("%.1f", std::sqrt(vf)) +
           "× the stated noise. Likely causes: errors the model does not have (joint compliance under gravity, "
           "cable stretch, backlash, thermal drift: seed 002's arm shows them), the noise stated too small, "
           "outliers (a robust loss lists them), or a frame or sample that belongs to another set-up. Standard "
           "deviations computed from the stated noise are then too small by about that factor.";
  }
  if (vf < 0.5) {
    return "Variance factor " + Fmt("%.2f", vf) + ": the residuals are smaller than the stated noise (" +
           Fmt("%.2f", std::sqrt(vf)) +
           "×): the noise is probably stated too large, or the model has so many free values that it fits the "
           "noise; standard deviations are then too large.";
  }
  return {};
}

// The seed-002 evaluation (result.json "evaluation"): the touch error of each
// way of correcting the hand-eye error, and the seed's own figures.
void AddEvaluationTable(Report* r, const nlohmann::json& e) {
  r->Heading(1, "Hand-eye evaluation (seed 002 protocol)");
  const std::vector<std::pair<const char*, const char*>> methods = {
      {"uncalibrated", "uncalibrated_m"}, {"kNN map", "knn_m"}, {"parametric", "parametric_m"}, {"hybrid", "hybrid_m"}};
  double smallest = 1.0;
  for (const auto& [label, key] : methods) {
    if (e.contains(key) && e[key].is_number()) smallest = std::min(smallest, e[key].get<double>());
  }
  const DisplayUnit u = LengthUnit(smallest);
  std::vector<std::vector<std::string>> rows;
  for (const auto& [label, key] : methods) {
    if (e.contains(key) && e[key].is_number()) rows.push_back({label, In(u, e[key].get<double>())});
  }
  r->Table({"method", std::string("mean touch error [") + u.name + "]"}, rows);
  std::string text = "Over " + std::to_string(e.value("tests", 0)) + " test placements (" +
                     std::to_string(e.value("failures", 0)) + " dropped), protocol " + e.value("protocol", "?") + ".";
  if (e.contains("seed_reference")) text += " The seed reports: " + JsonText(e["seed_reference"]) + ".";
  r->Paragraph(text);
}

namespace {

// URDF origins are over-complete (six values and an offset per joint): what
// the analysis made of them, in one paragraph near the top.
std::string Capitalized(std::string s) {
  if (!s.empty()) s[0] = static_cast<char>(std::toupper(static_cast<unsigned char>(s[0])));
  return s;
}

// Every frame's accuracy: what the data determine, what the covariance
// predicts, and (simulated data) what it is against the truth.
void AddFrameAccuracy(Report* r, const FrameAccuracyReport& fa) {
  r->Heading(1, "Accuracy of every frame");
  r->Paragraph("Poses in the frame of " + (fa.reference == "root" ? std::string("the robot's root") : "'" + fa.reference + "' (where the measurements are taken: the robot's base sits where the data put it)") +
               ". Predicted: the covariance carried to each frame, 1σ rms over the configurations measured and over "
               "the workspace (" + fa.workspace_source + "). A frame is determined when no combination the data "
               "cannot see moves it; otherwise its calibrated pose is the nominal one plus a part these data cannot "
               "see, and the prediction holds only for the part they do (marked \"seen part\"; priors on the values "
               "involved make it whole)." +
               (fa.reference == "root" ? std::string()
                                       : " The last column judges the same frames in the robot's root frame, where it is "
                                         "commanded: the base's own pose there is one no measurement of '" +
                                             fa.reference + "' sees."));
  for (const std::string& e : fa.extrapolation) r->Paragraph(Capitalized(e) + ".", true);
  const std::vector<std::string> warnings = UndeterminedFrameWarnings(fa);
  if (!warnings.empty()) {
    r->Paragraph(std::to_string(warnings.size()) + " frames moved by free values are not determined by these data:", true);
    r->List(warnings);
  }
  double largest = 0;
  bool truth = false;
  for (const FrameAccuracy& f : fa.frames) {
    largest = std::max({largest, f.workspace.position_std_m, f.measured.position_std_m});
    truth |= f.workspace.has_truth || f.measured.has_truth;
    if (f.workspace.has_truth) largest = std::max(largest, f.workspace.nominal_position_m);
  }
  const DisplayUnit lu = LengthUnit(largest);
  const DisplayUnit au = AngleUnit(1e-3);
  std::vector<std::string> header = {"frame",
                                     "determined",
                                     std::string("predicted σ measured [") + lu.name + ", " + au.name + "]",
                                     std::string("predicted σ workspace [") + lu.name + ", " + au.name + "]"};
  const bool root_too = fa.reference != "root";
  if (truth) {
    header.push_back(std::string("vs truth, held-out: nominal → calibrated [") + lu.name + ", " + au.name + "]");
    header.push_back(std::string("vs truth, workspace: nominal → calibrated [") + lu.name + ", " + au.name + "]");
    if (root_too) header.push_back(std::string("the same in the robot's root frame, workspace [") + lu.name + ", " + au.name + "]");
  }
  std::vector<std::vector<std::string>> rows;
  auto pair = [&](double p, double o) { return In(lu, p) + ", " + In(au, o); };
  auto predicted = [&](const RegionAccuracy& a) {
    return a.predicted ? pair(a.position_std_m, a.orientation_std_rad) : std::string("– (no covariance)");
  };
  for (const FrameAccuracy& f : fa.frames) {
    const std::string det = !f.moved ? "held (nothing free moves it)"
                            : f.position_determined && f.orientation_determined ? "yes"
                            : !f.position_determined && !f.orientation_determined ? "no"
                            : !f.position_determined ? "orientation only" : "position only";
    const std::string partial = f.prediction_complete ? "" : " (seen part)";
    std::vector<std::string> row = {f.name + (f.setup ? " (set-up)" : ""),
                                    det,
                                    predicted(f.measured) + partial,
                                    predicted(f.workspace) + partial};
    if (truth) {
      auto vs = [&](const RegionAccuracy& a) {
        if (!a.has_truth) return std::string("–");
        return pair(a.nominal_position_m, a.nominal_orientation_rad) + " → " +
               pair(a.calibrated_position_m, a.calibrated_orientation_rad);
      };
      row.push_back(vs(f.measured));
      row.push_back(vs(f.workspace));
      if (root_too) row.push_back(vs(f.root.workspace));
    }
    rows.push_back(row);
  }
  r->Table(header, rows);
}

std::string OverCompleteNote(const CalibrationProblem& job, const AnalyzedRun& analyzed) {
  int origin_joints = 0;
  for (const Joint& j : job.model->joints) {
    origin_joints += j.convention == Convention::kOrigin && j.type != JointType::kFixed;
  }
  const Identifiability& id = analyzed.before;
  if (origin_joints == 0 || id.dependent.empty()) return {};
  char line[700];
  std::snprintf(line,
                sizeof line,
                "Over-complete parameters: %d joints are URDF origins (x, y, z, a rotation vector rx, ry, rz after the URDF's rotation, and an offset each), "
                "%zu values free with the other frames' values, and these data determine %d combinations of them. The "
                "identifiability "
                "analysis found the %zu they cannot see (listed under Not identifiable) and chose %zu identifiable "
                "values (pivoted QR, preferences honoured)%s. A fit without this step would wander along the unseen "
                "directions and report meaningless uncertainties.",
                origin_joints,
                id.columns.size(),
                id.rank,
                id.dependent.size(),
                id.base.size(),
                analyzed.auto_fixed.empty() ? "; set identifiability.auto_fix to hold the others"
                                            : "; auto_fix held the others at their initial values");
  return line;
}

}  // namespace

Report RunReport(const CalibrationProblem& job,
                 const AnalyzedRun& analyzed,
                 const ReportPlots& plots,
                 const RunFindings& findings,
                 const nlohmann::json& extra) {
  const RunResult& result = analyzed.run;
  const TrialResult& best = result.trials[result.best];
  Report r("Calibration report: " + job.name);
  if (!job.description.empty()) r.Paragraph(job.description);
  r.Paragraph("Robot " + job.model->name + ", " + std::to_string(analyzed.solved_set.NumFree()) +
              " free parameters solved, " + std::to_string(result.num_residuals) + " residuals, " +
              std::to_string(result.trials.size()) + " start(s); best start " + std::to_string(result.best + 1) + ": " +
              best.termination + " after " + std::to_string(best.iterations) + " iterations in " +
              Fmt("%.3f", best.time_s) + " s.");
  if (!best.diagnosis.empty()) r.Paragraph("Solver: " + best.diagnosis + ".", true);
  if (analyzed.bias) {
    // The largest correction against the value's own std.
    const BiasEstimate& b = *analyzed.bias;
    const std::map<std::string, double> std_by_name = StdByName(analyzed.at_solution.covariance);
    std::string largest;
    double ratio = -1;
    for (size_t k = 0; k < b.parameters.size(); ++k) {
      auto sd = std_by_name.find(b.parameters[k]);
      if (sd == std_by_name.end() || !(sd->second > 0)) continue;
      if (std::abs(b.bias[k]) / sd->second > ratio) {
        ratio = std::abs(b.bias[k]) / sd->second;
        largest = b.parameters[k] + " by " + Fmt("%+.2f", -b.bias[k] / sd->second) + " σ";
      }
    }
    r.Paragraph("Bias correction (analysis.bias_correction_draws): the least-squares estimate minus its bias, "
                "estimated from " + std::to_string(b.converged) + " of " + std::to_string(b.draws) +
                " datasets redrawn from it with the stated noise" +
                (largest.empty() ? std::string(".") : "; the largest correction moved " + largest + ".") +
                " Values, errors and covariance below are the corrected estimate's (result.json bias_correction).");
  }
  const PlausibilityCheck& plausible = findings.plausibility;
  if (!plausible.ok()) {
    r.Paragraph(std::string(plausible.accepted ? "Implausible, accepted by the job (\"accept_implausible\": true):"
                                               : "Implausible: the run exits 1 and robot.urdf is not written (set "
                                                 "\"accept_implausible\": true to accept it):"),
                true);
    r.List(plausible.reasons);
  }
  const std::string overcomplete = OverCompleteNote(job, analyzed);
  if (!overcomplete.empty()) r.Paragraph(overcomplete);
  const std::string misfit = MisfitNote(analyzed.at_solution.covariance);
  if (!misfit.empty()) r.Paragraph(misfit, true);
  AddFrameAccuracy(&r, findings.frames);
  AddPlotNote(&r, plots);
  AddErrorSection(&r, best, plots);
  AddRegionSection(&r, findings, plots);
  if (extra.contains("evaluation")) AddEvaluationTable(&r, extra["evaluation"]);
  if (extra.contains("dh_table")) {
    const nlohmann::json& dh = extra["dh_table"];
    if (dh.value("written", false)) {
      char line[600];
      std::snprintf(line,
                    sizeof line,
                    "dh_table.csv: the calibrated model as standard DH in mm and degrees (base transform, a, d, alpha, "
                    "theta offset per joint, the frames after the last DH frame), the same kinematics to %.1g (m and "
                    "rotation-matrix entries).",
                    std::max(dh.value("check_error", 0.0), 1e-15));
      const std::string not_written = dh.value("robot_dh_json_not_written", std::string());
      r.Paragraph(line + (not_written.empty() ? std::string(" robot_dh.json holds it as a model.")
                                              : " No robot_dh.json: " + not_written + "."));
      for (const nlohmann::json& p : dh["near_parallel"]) {
        std::snprintf(line,
                      sizeof line,
                      "The axes of %s and %s are %.3g deg from parallel: standard DH puts their common normal %.3g m "
                      "away (large d values that cancel). Exact, but ill-conditioned: where the controller allows, "
                      "prefer the URDF or Hayati's beta.",
                      p["joints"][0].get<std::string>().c_str(),
                      p["joints"][1].get<std::string>().c_str(),
                      p["angle_rad"].get<double>() * 180 / M_PI,
                      p["common_normal_distance_m"].get<double>());
        r.Paragraph(line, true);
      }
    } else {
      r.Paragraph("No standard DH table: " + dh.value("reason", std::string()) + ".");
    }
  }
  if (extra.contains("robot_urdf") && !extra["robot_urdf"].value("written", true)) {
    r.Paragraph("robot.urdf was not written: " + extra["robot_urdf"].value("reason", std::string()) +
                    ". robot.json and joint_table.csv hold the calibrated values.",
                true);
  }
  AddStartsSection(&r, result);
  AddWorstSamples(&r, job, findings.residuals);
  AddOutliers(&r, job, findings.residuals);
  AddParameterSection(&r, job, analyzed, findings);
  AddIdentifiabilitySection(
      &r, analyzed.at_solution.identifiability, analyzed.at_solution.covariance, analyzed.auto_fixed, plots);
  AddContributions(&r, analyzed.at_solution.identifiability, findings.contributions);
  if (findings.validation) AddValidation(&r, *findings.validation);
  return r;
}

Report AnalysisReport(const CalibrationProblem& job, const Analysis& analysis, const ReportPlots& plots) {
  Report r("Identifiability analysis: " + job.name);
  if (!job.description.empty()) r.Paragraph(job.description);
  r.Paragraph("At the job's initial (nominal) values of robot " + job.model->name +
              ", before any fit; standard deviations follow from the stated measurement noise.");
  AddPlotNote(&r, plots);
  PerCoordinate<bool> all;
  for (int b = 0; b < job.layout.size(); ++b) all.emplace_back(job.layout[b].TangentSize(), true);
  const Metrics m = Evaluate(job, job.initial, job.parameters, all);
  const DisplayUnit u = ErrorUnit({&m.all, &m.held_out});
  r.Heading(1, std::string("End-effector error at the initial values [") + u.name + "]");
  std::vector<std::vector<std::string>> rows = {StatsRow("samples", m.all, u)};
  if (m.has_held_out) rows.push_back(StatsRow("held-out vs truth", m.held_out, u));
  r.Table({"set", "mean", "rms", "median", "max"}, rows);
  for (const std::string& f : plots.files) {
    if (f == "plots/errors.svg") r.Image("plot-errors", f, "per-sample error histogram at the initial values");
  }
  r.Heading(1, "Parameters");
  const std::map<std::string, double> std_by_name = StdByName(analysis.covariance);
  rows.clear();
  for (const FreeColumn& c : analysis.identifiability.columns) {
    auto sd = std_by_name.find(c.name);
    rows.push_back({c.name,
                    Fmt("%.5f", CoordinateValues(job.layout, job.initial, job.initial)[c.index]),
                    sd != std_by_name.end() ? Fmt("%.3e", sd->second) : std::string("not identifiable (dependent)")});
  }
  r.Table({"name", "nominal", "predicted std"}, rows);
  AddIdentifiabilitySection(&r, analysis.identifiability, analysis.covariance, {}, plots);
  return r;
}

void WriteResidualsCsv(const CalibrationProblem& job,
                       const std::vector<SampleResidual>& residuals,
                       const std::filesystem::path& file) {
  std::vector<std::vector<std::string>> rows;
  for (const SampleResidual& s : residuals) {
    rows.push_back({job.datasets[s.dataset].spec.name,
                    std::to_string(s.sample),
                    Fmt("%.9f", s.before_m),
                    Fmt("%.9f", s.after_m),
                    Fmt("%.6f", s.whitened),
                    std::to_string(s.dimension)});
  }
  WriteCsv(file,
           {"dataset", "sample", "error_before_m", "error_after_m", "whitened_norm", "dimension"},
           rows,
           "per sample (dataset order, sample index within it): the kind's error [m] before and after the fit, "
           "and |W r| after (units of the stated noise)");
}

namespace {

// The nominal and the calibrated model as standard DH (models/dh_conversion.h),
// for models with a joint of another convention.
struct DhTables {
  bool wanted = false;
  DhConversion nominal, calibrated;
  std::string model_file_reason;  // why robot_dh.json is not written
};

DhTables ConvertedDh(const RobotModel& nominal, const RobotModel& calibrated) {
  DhTables t;
  for (const Joint& j : nominal.joints) t.wanted |= j.convention != Convention::kDh;
  if (!t.wanted) return t;
  t.nominal = ConvertToDh(nominal);
  t.calibrated = ConvertToDh(calibrated);
  // robot_dh.json only when a robot file can hold it (far-off common normals
  // give d values beyond a robot file's range).
  if (t.calibrated.ok) {
    try {
      RobotModelFromJson(RobotModelToJson(t.calibrated.model), "robot_dh.json");
    } catch (const InputError& e) {
      t.model_file_reason = e.what();
    }
  }
  return t;
}

nlohmann::json DhTableJson(const DhTables& t) {
  const bool written = t.nominal.ok && t.calibrated.ok;
  nlohmann::json near = nlohmann::json::array();
  for (const NearParallelAxes& p : t.calibrated.near_parallel) {
    near.push_back(
        {{"joints", {p.first, p.second}}, {"angle_rad", p.angle_rad}, {"common_normal_distance_m", p.distance_m}});
  }
  return {{"written", written},
          {"files",
           !written                      ? nlohmann::json::array()
           : t.model_file_reason.empty() ? nlohmann::json({"dh_table.csv", "robot_dh.json"})
                                         : nlohmann::json({"dh_table.csv"})},
          {"robot_dh_json_not_written", t.model_file_reason},
          {"reason", written ? "" : (t.calibrated.ok ? t.nominal.reason : t.calibrated.reason)},
          {"check_error", t.calibrated.check_error},
          {"near_parallel", near}};
}

}  // namespace

RunOutputNotes WriteRunOutputs(const CalibrationProblem& job,
                                         const AnalyzedRun& run,
                                         const std::filesystem::path& dir,
                                         const nlohmann::json& extra,
                                         const std::vector<std::pair<std::string, nlohmann::json>>& files,
                                         bool plots_wanted,
                                         const ValidationResult* validation) {
  const TrialResult& best = run.run.trials[run.run.best];
  const RunFindings findings = ComputeFindings(job, run, validation);
  const std::vector<SampleResidual>& residuals = findings.residuals;
  RobotModel calibrated = ModelWithValues(job, best.final);
  calibrated.description =
      "Calibrated by job '" + job.name + "' from " + job.model->name + ". " + job.model->description;
  // The calibrated URDF, checked by reading it back; when it cannot be
  // written the other outputs stay and say why.
  std::vector<std::string> warnings;
  nlohmann::json more = extra;
  std::string urdf;
  const PlausibilityCheck& plausible = findings.plausibility;
  if (IsUrdfFile(job.robot_file) && !plausible.ok() && !plausible.accepted) {
    more["robot_urdf"] = {{"written", false},
                          {"file", ""},
                          {"reason", "the result is implausible (see plausibility); \"accept_implausible\": true "
                                     "writes it anyway"}};
  } else if (IsUrdfFile(job.robot_file)) {
    std::string why;
    urdf = CheckedCalibratedUrdf(ReadInputFile(job.robot_file), job.robot_file.string(), calibrated, &why);
    more["robot_urdf"] = {{"written", !urdf.empty()}, {"file", urdf.empty() ? "" : "robot.urdf"}, {"reason", why}};
    if (urdf.empty()) {
      warnings.push_back("robot.urdf not written: " + why +
                         " (robot.json and joint_table.csv hold the calibrated values)");
    }
  }
  // robot.json and nominal_robot.json only when they read back (an accepted
  // implausible result may put a set-up frame beyond 100 m); the rest stays.
  RobotModel nominal = ModelWithValues(job, job.initial);
  nominal.description = "Nominal model of job '" + job.name + "' (the robot with the job's frames, at the values the fit "
                        "started from). " + job.model->description;
  const std::string robot_problem = RobotFileProblem(calibrated, "robot.json");
  const std::string nominal_problem = RobotFileProblem(nominal, "nominal_robot.json");
  for (const std::string& p : {robot_problem, nominal_problem}) {
    if (!p.empty()) warnings.push_back("not written, it would not read back: " + p + " (result.json holds the values)");
  }
  if (!robot_problem.empty()) more["robot_json_not_written"] = robot_problem;
  if (!nominal_problem.empty()) more["nominal_robot_json_not_written"] = nominal_problem;
  // Models not in standard DH are also written as a standard DH table.
  const DhTables dh = ConvertedDh(*job.model, calibrated);
  if (dh.wanted) more["dh_table"] = DhTableJson(dh);
  const std::string undetermined = UndeterminedFramesLine(findings.frames);
  if (!undetermined.empty()) warnings.push_back(undetermined);
  for (const std::string& e : findings.frames.extrapolation) warnings.push_back(e);
  nlohmann::json result = ResultJson(job, run, findings);
  result.update(more);
  WriteJsonFile(dir / "result.json", result);
  for (const auto& [name, json] : files) WriteJsonFile(dir / name, json);
  WriteJsonFile(
      dir / "identifiability.json",
      IdentifiabilityJson(run.at_solution.identifiability, run.at_solution.covariance, run.auto_fixed));
  if (robot_problem.empty()) SaveRobotModel(calibrated, dir / "robot.json");
  // The model the fit started from, with the job's set-up frames (and the
  // registration the data guessed): what `calib correct --nominal` and
  // `calib evaluate` compare the calibrated one with.
  if (nominal_problem.empty()) SaveRobotModel(nominal, dir / "nominal_robot.json");
  WriteTextFile(dir / "joint_table.csv", JointTableCsv(*job.model, calibrated));
  if (!urdf.empty()) WriteTextFile(dir / "robot.urdf", urdf);
  if (dh.nominal.ok && dh.calibrated.ok) {
    WriteTextFile(dir / "dh_table.csv", JointTableCsv(dh.nominal.model, dh.calibrated.model));
    if (dh.model_file_reason.empty()) SaveRobotModel(dh.calibrated.model, dir / "robot_dh.json");
  }
  std::vector<double> before, after;
  for (const SampleResidual& s : residuals) {
    before.push_back(s.before_m);
    after.push_back(s.after_m);
  }
  const nlohmann::json errors = {{{"label", "before"}, {"values", Millimetres(before)}},
                                 {{"label", "after"}, {"values", Millimetres(after)}}};
  ReportPlots plots =
      plots_wanted ? DrawReportPlots(PlotData(run.at_solution.identifiability, run.at_solution.covariance, errors), dir)
                   : ReportPlots{{}, "Plots not drawn (--noplots)."};
  if (plots_wanted && !findings.regions.empty() && !plots.files.empty()) {
    std::vector<svg::RangeBar> bars;
    for (const RegionResidual& g : findings.regions) {
      const double m = g.mean_m.norm() * 1e3, se = g.standard_error_m.norm() * 1e3;
      bars.push_back({g.dataset + ": " + g.region, m, std::max(0.0, m - 2 * se), m + 2 * se, g.max_abs_z > 3});
    }
    WriteTextFile(dir / "plots" / "region_bias.svg",
                  svg::RangeBars("Mean residual by region (±2 standard errors; second colour: a component beyond 3)",
                                 "|mean residual| [mm]",
                                 bars,
                                 false));
    plots.files.push_back("plots/region_bias.svg");
  }
  WriteResidualsCsv(job, residuals, dir / "residuals.csv");
  const Report report = RunReport(job, run, plots, findings, more);
  WriteTextFile(dir / "report.md", report.Markdown());
  WriteTextFile(dir / "report.html", report.Html(dir));
  return {warnings, FrameAccuracyLines(findings.frames), plausible};
}

void WriteAnalysisOutputs(const CalibrationProblem& job,
                          const Analysis& analysis,
                          const std::filesystem::path& dir,
                          bool plots_wanted) {
  WriteJsonFile(dir / "identifiability.json",
                IdentifiabilityJson(analysis.identifiability, analysis.covariance, {}));
  const nlohmann::json errors = {
      {{"label", "at the initial values"}, {"values", Millimetres(AllSampleErrors(job, job.initial))}}};
  const ReportPlots plots = plots_wanted
                                ? DrawReportPlots(PlotData(analysis.identifiability, analysis.covariance, errors), dir)
                                : ReportPlots{{}, "Plots not drawn (--noplots)."};
  const Report report = AnalysisReport(job, analysis, plots);
  WriteTextFile(dir / "report.md", report.Markdown());
  WriteTextFile(dir / "report.html", report.Html(dir));
}

void WriteEvaluationOutputs(const CalibrationProblem& job,
                            const ModelEvaluation& e,
                            const std::filesystem::path& model_file,
                            const std::filesystem::path& dir) {
  nlohmann::json datasets = nlohmann::json::array();
  for (const Dataset& d : job.datasets) {
    datasets.push_back({{"name", d.spec.name},
                        {"kind", d.spec.kind},
                        {"path", d.spec.path.string()},
                        {"samples", d.builder->num_samples()}});
  }
  std::vector<std::string> registered;
  for (const Coordinate& c : Coordinates(job.layout)) {
    if (c.block < job.layout.num_model_blocks() && job.parameters.free[c.block][c.index]) registered.push_back(c.name);
  }
  const nlohmann::json out = {{"model", model_file.string()},
                              {"robot", job.model->name},
                              {"datasets", datasets},
                              {"own_values_fitted", e.own_fitted},
                              {"registered", registered},
                              {"initial_guesses", job.initial_guesses},
                              {"metrics", MetricsJson(job, e.metrics)},
                              {"variance_factor", e.variance_factor},
                              {"noise_stated", e.noise_stated}};
  WriteJsonFile(dir / "evaluation.json", out);
  WriteResidualsCsv(job, e.residuals, dir / "residuals.csv");
  Report r("Evaluation: " + job.model->name);
  r.Paragraph("Model " + model_file.string() + " (robot " + job.model->name + ") scored on " +
              std::to_string(e.metrics.all.count) + " samples it was not fitted to" +
              (e.own_fitted ? "; " + std::to_string(e.own_fitted) +
                                  " values fitted with the model held (the datasets' own unknowns, e.g. contact "
                                  "points" +
                                  (registered.empty() ? std::string() : ", and the set-up frames given to --register") +
                                  ")"
                            : "") +
              ".");
  const DisplayUnit u = ErrorUnit({&e.metrics.all, &e.metrics.held_out});
  std::vector<std::vector<std::string>> rows = {StatsRow("all samples", e.metrics.all, u)};
  for (size_t d = 0; d < job.datasets.size(); ++d)
    rows.push_back(StatsRow(job.datasets[d].spec.name, e.metrics.per_dataset[d], u));
  if (e.metrics.has_held_out) rows.push_back(StatsRow("held-out vs truth", e.metrics.held_out, u));
  r.Heading(1, std::string("Error [") + u.name + "]");
  r.Table({"", "mean", "rms", "median", "max"}, rows);
  r.Paragraph(std::string(e.noise_stated
                              ? "Variance factor (≈ 1 when the model explains the data to their stated noise): "
                              : "Noise not stated; mean squared whitened residual: ") +
              Fmt("%.3f", e.variance_factor) + ".");
  AddWorstSamples(&r, job, e.residuals);
  WriteTextFile(dir / "report.md", r.Markdown());
}

}  // namespace calib
