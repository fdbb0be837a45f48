// result.json of a run: every number a program reads, in one object.
#include "calib/report/output_parts.h"

#include <algorithm>
#include <cmath>
#include <map>

#include "calib/analysis/monte_carlo.h"
#include "models/base/format.h"

namespace calib {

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

// Standard deviation of each covariance parameter by name.
std::map<std::string, double> StdByName(const CovarianceReport& cov) {
  std::map<std::string, double> out;
  if (!cov.ok) return out;
  for (size_t i = 0; i < cov.parameters.size(); ++i) out[cov.parameters[i]] = cov.std[i];
  return out;
}

namespace {

nlohmann::json ParametersJson(const CalibrationProblem& job, const AnalyzedRun& analyzed, const RunFindings& findings) {
  const std::map<std::string, double>& truth_eq = findings.truth_equivalent;
  const RunResult& result = analyzed.run;
  const std::map<std::string, double> std_by_name = StdByName(analyzed.at_solution.covariance);
  const bool truth = TruthValues(job).has_value();
  nlohmann::json params = nlohmann::json::array();
  const CoordinateTable& table = findings.coordinates;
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
      if (findings.truth_check && findings.truth_check->z_scores.count(c.name)) {
        p["z_score"] = findings.truth_check->z_scores.at(c.name);
      }
    }
    params.push_back(p);
  }
  return params;
}

// How a start's solve ended, as both trials[] and solver name it.
nlohmann::json TrialOutcomeJson(const TrialResult& r) {
  nlohmann::json j = OutcomeJson(r);
  j.update({{"variance_factor", r.variance_factor}, {"diagnosis", r.diagnosis}, {"time_s", r.time_s}});
  return j;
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
    nlohmann::json trial = TrialOutcomeJson(r);
    trial.update({{"index", t},
                  {"final_parameters", finals},
                  {"before", MetricsJson(job, r.before)},
                  {"after", MetricsJson(job, r.after)},
                  {"converged", r.converged}});
    trials.push_back(trial);
  }
  return trials;
}

nlohmann::json SolverJson(const CalibrationProblem& job, const RunResult& result) {
  const TrialResult& best = result.trials[result.best];
  nlohmann::json solver = TrialOutcomeJson(best);
  solver.update({{"message", best.message},
                 {"num_residuals", result.num_residuals},
                 {"num_free_parameters", job.parameters.NumFree()},
                 {"linear_solver", LinearSolverNames().Name(job.solver.linear_solver)},
                 {"trust_region_strategy", TrustRegionNames().Name(job.solver.trust_region_strategy)}});
  return solver;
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
                        {"loss", LossTypeNames().Name(ds.spec.loss.type)},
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

nlohmann::json OutliersJson(const CalibrationProblem& job,
                            const std::vector<SampleResidual>& residuals,
                            const OutlierList& o) {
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
  nlohmann::json j = {
      {"method", ValidationMethodNames().Name(v.options.method)}, {"seed", v.options.seed}, {"fits", v.fits}};
  if (v.options.method == ValidationMethod::kSplit) {
    j["fraction"] = v.options.fraction;
  } else {
    j["folds"] = v.options.folds;
  }
  j["datasets"] = nlohmann::json::array();
  for (const HeldOutStats& h : v.datasets) j["datasets"].push_back(HeldOutJson(h));
  j["all"] = HeldOutJson(v.all);
  return j;
}

}  // namespace

namespace {

nlohmann::json BiasCorrectionJson(const BiasEstimate& b) {
  nlohmann::json values = nlohmann::json::array();
  for (size_t k = 0; k < b.parameters.size(); ++k) {
    values.push_back({{"name", b.parameters[k]}, {"bias", b.bias[k]}, {"standard_error", b.standard_error[k]}});
  }
  return {{"method", "parametric bootstrap: datasets redrawn from the estimate, solved again"},
          {"draws", b.draws},
          {"converged", b.converged},
          {"seed", b.seed},
          {"values", values}};
}

nlohmann::json ContributionsJson(const std::vector<DatasetContribution>& contributions) {
  nlohmann::json out = nlohmann::json::array();
  for (const DatasetContribution& c : contributions) {
    auto finite = [](double x) { return std::isfinite(x) ? nlohmann::json(x) : nlohmann::json("inf"); };
    out.push_back({{"name", c.name},
                   {"samples", c.samples},
                   {"rank_without", c.rank_without},
                   {"O1_without", c.O1_without},
                   {"volume_ratio", finite(c.volume_ratio)},
                   {"volume_ratio_per_parameter", finite(c.volume_ratio_per_parameter)}});
  }
  return out;
}

}  // namespace

nlohmann::json ResultJson(const CalibrationProblem& job, const AnalyzedRun& analyzed, const RunFindings& findings) {
  const std::vector<SampleResidual>& residuals = findings.residuals;
  const RunResult& result = analyzed.run;
  const TrialResult& best = result.trials[result.best];
  nlohmann::json out;
  out["job"] = {{"name", job.name}, {"file", job.file.string()}, {"robot", job.robot_file.string()}};
  if (!job.initial_guesses.empty()) out["initial_guesses"] = job.initial_guesses;
  out["parameters"] = ParametersJson(job, analyzed, findings);
  out["metrics"] = {{"before", MetricsJson(job, best.before)}, {"after", MetricsJson(job, best.after)}};
  if (const std::optional<TruthCheck>& check = findings.truth_check) {
    out["metrics"]["truth_check"] = {{"count", check->count},
                                     {"z_rms", check->z_rms},
                                     {"z_max_abs", check->z_max_abs},
                                     {"beyond_3_sigma", check->beyond_3_sigma}};
    if (findings.model_error_rms_m) out["metrics"]["truth_check"]["model_error_rms_m"] = *findings.model_error_rms_m;
  }
  if (!findings.regions.empty()) {
    out["residuals_by_region"] = {{"components", {"along", "across", "normal"}},
                                  {"sign", "modelled - measured, metres"},
                                  {"after", RegionsJson(findings.regions)}};
    if (!findings.regions_truth.empty()) out["residuals_by_region"]["truth"] = RegionsJson(findings.regions_truth);
  }
  if (analyzed.bias) out["bias_correction"] = BiasCorrectionJson(*analyzed.bias);
  if (!findings.contributions.empty()) out["dataset_contributions"] = ContributionsJson(findings.contributions);
  out["outliers"] = OutliersJson(job, residuals, findings.outliers);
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

}  // namespace calib
