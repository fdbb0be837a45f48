// report.md and report.html of a run and of `calib analyze`: the findings in words, tables and plots.
#include "calib/report/output_parts.h"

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
#include "models/base/format.h"
#include "models/dh_conversion.h"

namespace calib {

DisplayUnit LengthUnit(double largest_m) {
  if (largest_m < 1e-3) return {"µm", 1e6, "%.2f"};
  if (largest_m < 1.0) return {"mm", 1e3, "%.4f"};
  return {"m", 1.0, "%.6f"};
}

DisplayUnit AngleUnit(double largest_rad) {
  if (largest_rad < 0.01) return {"mrad", 1e3, "%.4f"};
  return {"deg", 180.0 / M_PI, "%.4f"};
}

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

namespace {

void AddOutliers(Report* r,
                 const CalibrationProblem& job,
                 const std::vector<SampleResidual>& residuals,
                 const OutlierList& o) {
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

void AddValidation(Report* r, const ValidationResult& v) {
  r->Heading(1, "Held-out validation");
  const std::string how =
      v.options.method == ValidationMethod::kSplit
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
  const CoordinateTable& table = findings.coordinates;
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
      std::string z = "-";
      if (findings.truth_check && findings.truth_check->z_scores.count(c.name)) {
        z = Fmt("%+.2f", findings.truth_check->z_scores.at(c.name));
      }
      row.push_back(z);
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


// A variance factor far from 1 with the noise stated: the model does not
// explain the data to their noise, and why that usually is.
std::string MisfitNote(const Misfit& m) {
  const double vf = m.variance_factor;
  if (m.kind == Misfit::kTooLarge) {
    return "Model misfit: variance factor " + Fmt("%.2f", vf) + ", the residuals are " + Fmt("%.1f", std::sqrt(vf)) +
           "× the stated noise. Likely causes: errors the model does not have (joint compliance under gravity, "
           "cable stretch, backlash, thermal drift: the JPL study's WAM arm shows them), the noise stated too small, "
           "outliers (a robust loss lists them), or a frame or sample that belongs to another set-up. Standard "
           "deviations computed from the stated noise are then too small by about that factor.";
  }
  if (m.kind == Misfit::kTooSmall) {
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
  r->Heading(1, "Hand-eye evaluation (protocol of the JPL ARM-S study)");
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

std::string Capitalized(std::string s) {
  if (!s.empty()) s[0] = static_cast<char>(std::toupper(static_cast<unsigned char>(s[0])));
  return s;
}

// What the frame table shows, what the data leave unseen, where the workspace is extrapolated.
void AddFrameAccuracyIntro(Report* r, const FrameAccuracyReport& fa) {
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
}

// Every frame's accuracy: what the data determine, what the covariance
// predicts, and (simulated data) what it is against the truth.
void AddFrameAccuracy(Report* r, const FrameAccuracyReport& fa) {
  r->Heading(1, "Accuracy of every frame");
  AddFrameAccuracyIntro(r, fa);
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

// URDF origins are over-complete (six values and an offset per joint): what
// the analysis made of them, in one paragraph near the top.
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

// Robot, free values, residuals, starts, and how the best one ended.
void AddRunSummary(Report* r, const CalibrationProblem& job, const AnalyzedRun& analyzed) {
  const RunResult& result = analyzed.run;
  const TrialResult& best = result.trials[result.best];
  if (!job.description.empty()) r->Paragraph(job.description);
  r->Paragraph("Robot " + job.model->name + ", " + std::to_string(analyzed.solved_set.NumFree()) +
               " free parameters solved, " + std::to_string(result.num_residuals) + " residuals, " +
               std::to_string(result.trials.size()) + " start(s); best start " + std::to_string(result.best + 1) +
               ": " + best.termination + " after " + std::to_string(best.iterations) + " iterations in " +
               Fmt("%.3f", best.time_s) + " s.");
  if (!best.diagnosis.empty()) r->Paragraph("Solver: " + best.diagnosis + ".", true);
}

// The bias correction, and its largest correction against the value's own std.
void AddBiasCorrectionNote(Report* r, const AnalyzedRun& analyzed) {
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
  r->Paragraph("Bias correction (analysis.bias_correction_draws): the least-squares estimate minus its bias, "
               "estimated from " + std::to_string(b.converged) + " of " + std::to_string(b.draws) +
               " datasets redrawn from it with the stated noise" +
               (largest.empty() ? std::string(".") : "; the largest correction moved " + largest + ".") +
               " Values, errors and covariance below are the corrected estimate's (result.json bias_correction).");
}

void AddPlausibilityNote(Report* r, const PlausibilityCheck& plausible) {
  if (plausible.ok()) return;
  r->Paragraph(std::string(plausible.accepted ? "Implausible, accepted by the job (\"accept_implausible\": true):"
                                              : "Implausible: the run exits 1 and robot.urdf is not written (set "
                                                "\"accept_implausible\": true to accept it):"),
               true);
  r->List(plausible.reasons);
}

// What the optional exports say of themselves (result.json "dh_table", "robot_urdf").
void AddDhTableNote(Report* r, const nlohmann::json& dh) {
  if (dh.value("written", false)) {
    char line[600];
    std::snprintf(line,
                  sizeof line,
                  "dh_table.csv: the calibrated model as standard DH in mm and degrees (base transform, a, d, alpha, "
                  "theta offset per joint, the frames after the last DH frame), the same kinematics to %.1g (m and "
                  "rotation-matrix entries).",
                  std::max(dh.value("check_error", 0.0), 1e-15));
    const std::string not_written = dh.value("robot_dh_json_not_written", std::string());
    r->Paragraph(line + (not_written.empty() ? std::string(" robot_dh.json holds it as a model.")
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
      r->Paragraph(line, true);
    }
  } else {
    r->Paragraph("No standard DH table: " + dh.value("reason", std::string()) + ".");
  }
}

}  // namespace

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

Report RunReport(const CalibrationProblem& job,
                 const AnalyzedRun& analyzed,
                 const ReportPlots& plots,
                 const RunFindings& findings,
                 const nlohmann::json& extra) {
  const RunResult& result = analyzed.run;
  const TrialResult& best = result.trials[result.best];
  Report r("Calibration report: " + job.name);
  AddRunSummary(&r, job, analyzed);
  if (analyzed.bias) AddBiasCorrectionNote(&r, analyzed);
  AddPlausibilityNote(&r, findings.plausibility);
  const std::string overcomplete = OverCompleteNote(job, analyzed);
  if (!overcomplete.empty()) r.Paragraph(overcomplete);
  const std::string misfit = MisfitNote(findings.misfit);
  if (!misfit.empty()) r.Paragraph(misfit, true);
  AddFrameAccuracy(&r, findings.frames);
  AddPlotNote(&r, plots);
  AddErrorSection(&r, best, plots);
  AddRegionSection(&r, findings, plots);
  if (extra.contains("evaluation")) AddEvaluationTable(&r, extra["evaluation"]);
  if (extra.contains("dh_table")) AddDhTableNote(&r, extra["dh_table"]);
  if (extra.contains("robot_urdf") && !extra["robot_urdf"].value("written", true)) {
    r.Paragraph("robot.urdf was not written: " + extra["robot_urdf"].value("reason", std::string()) +
                    ". robot.json and joint_table.csv hold the calibrated values.",
                true);
  }
  AddStartsSection(&r, result);
  AddWorstSamples(&r, job, findings.residuals);
  AddOutliers(&r, job, findings.residuals, findings.outliers);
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

}  // namespace calib
