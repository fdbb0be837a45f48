// report.md and report.html of a run and of `calib analyze`: the findings in words, tables and plots.
#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <limits>
#include <map>
#include <sstream>

#include "calib/analysis/monte_carlo.h"
#include "calib/report/output_parts.h"
#include "calib/report/pictures.h"
#include "calib/report/svg.h"
#include "datasets/io/csv.h"
#include "datasets/io/input_files.h"
#include "datasets/io/json_reader.h"
#include "datasets/io/robot_io.h"
#include "datasets/io/urdf_io.h"
#include "models/base/format.h"
#include "models/base/quantity.h"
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

// A length unit for a table whose values span [smallest_m, largest_m]: the
// unit that fits the largest (LengthUnit), with decimals enough for three
// significant digits of the smallest (at most six).
DisplayUnit ColumnUnit(double largest_m, double smallest_m) {
  static const char* kFormats[] = {"%.0f", "%.1f", "%.2f", "%.3f", "%.4f", "%.5f", "%.6f"};
  DisplayUnit u = LengthUnit(largest_m > 0 ? largest_m : 1.0);
  const double small = smallest_m * u.scale;
  int decimals = small > 0 && std::isfinite(small) ? 2 - static_cast<int>(std::floor(std::log10(small))) : 2;
  u.format = kFormats[std::clamp(decimals, 0, 6)];
  return u;
}

// One unit for a table of error statistics, from the largest and smallest figure it shows.
DisplayUnit ErrorUnit(const std::vector<const ErrorStats*>& stats) {
  double largest = 0, smallest = std::numeric_limits<double>::infinity();
  for (const ErrorStats* s : stats) {
    if (s->count == 0) continue;
    largest = std::max(largest, s->max_m);
    for (double x : {s->mean_m, s->rms_m, s->median_m}) {
      if (x > 0) smallest = std::min(smallest, x);
    }
  }
  return ColumnUnit(largest, smallest);
}

// The unit for a column of lengths (0 and non-finite values ignored).
DisplayUnit ColumnUnit(const std::vector<double>& values_m) {
  double largest = 0, smallest = std::numeric_limits<double>::infinity();
  for (double x : values_m) {
    if (!(std::abs(x) > 0) || !std::isfinite(x)) continue;
    largest = std::max(largest, std::abs(x));
    smallest = std::min(smallest, std::abs(x));
  }
  return ColumnUnit(largest, smallest);
}

namespace {

// Headings the verdict links to (Report::Anchor of each).
const std::string kVerdictHeading = "Verdict";
const std::string kFrameHeading = "Accuracy of every frame";
const std::string kValidationHeading = "Held-out validation";
const std::string kOutliersHeading = "Samples judged outliers";
const std::string kNotIdentifiableHeading = "Not identifiable";
const std::string kWeaklyIdentifiableHeading = "Weakly identifiable (σ/σ1 below the threshold)";
const std::string kOutputNotesHeading = "Notes on the output files";

void AddOutliers(Report* r,
                 const CalibrationProblem& job,
                 const std::vector<SampleResidual>& residuals,
                 const OutlierList& o) {
  r->Heading(1, kOutliersHeading);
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
  const size_t shown = std::min<size_t>(20, o.judged.size());
  std::vector<double> errors;
  for (size_t k = 0; k < shown; ++k) errors.push_back(residuals[o.judged[k]].after_m);
  const DisplayUnit u = ColumnUnit(errors);
  for (size_t k = 0; k < shown; ++k) {
    const SampleResidual& s = residuals[o.judged[k]];
    rows.push_back({job.datasets[s.dataset].spec.name,
                    std::to_string(s.sample),
                    In(u, s.after_m),
                    Fmt("%.2f", s.whitened),
                    "|W r| " + Fmt("%.1f", s.whitened / OutlierThreshold(s.dimension)) + "x the 0.999 level"});
  }
  if (!rows.empty()) {
    r->Table({"dataset", "sample", std::string("error after [") + u.name + "]", "whitened norm", "why"}, rows);
  }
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
  r->Heading(1, kValidationHeading);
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
  std::vector<const HeldOutStats*> shown;
  for (const HeldOutStats& h : v.datasets) shown.push_back(&h);
  if (v.datasets.size() > 1) shown.push_back(&v.all);
  std::vector<double> values;
  for (const HeldOutStats* h : shown) values.insert(values.end(), {h->rms_m, h->predicted_rms_m, h->mean_m});
  const DisplayUnit u = ColumnUnit(values);
  std::vector<std::vector<std::string>> rows;
  for (const HeldOutStats* h : shown) {
    rows.push_back({h->dataset,
                    std::to_string(h->samples),
                    In(u, h->rms_m),
                    std::isfinite(h->predicted_rms_m) ? In(u, h->predicted_rms_m) : "–",
                    std::isfinite(h->predicted_rms_m) ? Fmt("%.2f", h->rms_m / h->predicted_rms_m) : "–",
                    In(u, h->mean_m),
                    h->own_refitted > 0 ? std::to_string(h->own_refitted) : "0"});
  }
  const std::string unit = std::string(" [") + u.name + "]";
  r->Table({"dataset",
            "held-out samples",
            "rms" + unit,
            "predicted rms" + unit,
            "measured / predicted",
            "mean" + unit,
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
    r->Heading(2, kNotIdentifiableHeading);
    std::vector<std::string> items;
    for (const Combination& c : id.unidentifiable) items.push_back(c.words);
    r->List(items);
  }
  if (!id.weakly_identifiable.empty()) {
    r->Heading(2, kWeaklyIdentifiableHeading);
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
  std::vector<double> means;
  for (const TrialResult& tr : result.trials) means.insert(means.end(), {tr.before.all.mean_m, tr.after.all.mean_m});
  const DisplayUnit u = ColumnUnit(means);
  std::vector<std::vector<std::string>> rows;
  for (size_t t = 0; t < result.trials.size(); ++t) {
    const TrialResult& tr = result.trials[t];
    rows.push_back({std::to_string(t + 1),
                    In(u, tr.before.all.mean_m),
                    In(u, tr.after.all.mean_m),
                    tr.termination,
                    std::to_string(tr.iterations)});
  }
  const std::string unit = std::string(" [") + u.name + "]";
  r->Table({"start", "before mean" + unit, "after mean" + unit, "termination", "iterations"}, rows);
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
  r->Heading(1, kFrameHeading);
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

// How many values are free, how many the data determine, how many auto_fix held.
std::string FreeValuesText(const AnalyzedRun& analyzed) {
  const Identifiability& id = analyzed.at_solution.identifiability;
  const int free = static_cast<int>(id.columns.size()), held = static_cast<int>(analyzed.auto_fixed.size());
  std::string s = std::to_string(free) + " free values";
  if (id.rank == free) return s + ", all determined by the data";
  s += ", " + std::to_string(id.rank) + " determined by the data";
  if (held > 0) s += ", " + std::to_string(held) + " held at their initial values by auto_fix";
  if (free - id.rank > held) s += ", " + std::to_string(free - id.rank - held) + " combination(s) not seen";
  return s;
}

// Robot, free values, residuals, starts, and how the best one ended.
void AddRunSummary(Report* r, const CalibrationProblem& job, const AnalyzedRun& analyzed) {
  const RunResult& result = analyzed.run;
  const TrialResult& best = result.trials[result.best];
  if (!job.description.empty()) r->Paragraph(job.description);
  r->Paragraph("Robot " + job.model->name + ": " + FreeValuesText(analyzed) + "; " +
               std::to_string(result.num_residuals) + " residuals, " + std::to_string(result.trials.size()) +
               " start(s); best start " + std::to_string(result.best + 1) + ": " + best.termination + " after " +
               std::to_string(best.iterations) + " iterations in " + Fmt("%.3f", best.time_s) + " s.");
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

// The farthest common normal of nearly parallel axes in the standard-DH form (0: none).
double FarthestCommonNormal(const nlohmann::json& dh) {
  double farthest = 0;
  for (const nlohmann::json& p : dh["near_parallel"])
    farthest = std::max(farthest, p.value("common_normal_distance_m", 0.0));
  return farthest;
}

// What the optional standard-DH export says of itself (result.json
// "dh_table"), in a user's terms: what dh_table.csv holds, why robot_dh.json
// is not written when it is not, and where its form is ill-conditioned.
std::vector<std::string> DhTableNotes(const nlohmann::json& dh, bool urdf_written) {
  const std::string models = urdf_written ? "robot.json and robot.urdf are" : "robot.json is";
  if (!dh.value("written", false)) {
    return {"No dh_table.csv: this model has no standard DH form (" + dh.value("reason", std::string()) + "); " +
            models + " the calibrated model."};
  }
  std::vector<std::string> notes;
  char line[600];
  std::snprintf(line,
                sizeof line,
                "dh_table.csv (optional): the calibrated model as standard DH in mm and degrees (base transform, a, "
                "d, alpha, theta offset per joint, the frames after the last DH frame), the same kinematics to %.1g "
                "(m and rotation-matrix entries).",
                std::max(dh.value("check_error", 0.0), 1e-15));
  std::string text = line;
  if (dh.value("robot_dh_json_not_written", std::string()).empty()) {
    text += " robot_dh.json holds it as a model.";
  } else {
    const double farthest = FarthestCommonNormal(dh);
    text +=
        " robot_dh.json is not written: " +
        (farthest > 0 ? "the standard-DH form of this robot puts common normals up to " + Length(farthest) +
                            " away (nearly parallel axes, below), and its d values lie beyond what a robot file holds"
                      : std::string("some of its standard-DH values lie beyond what a robot file holds")) +
        ". dh_table.csv has the values; " + models + " the models to use.";
  }
  notes.push_back(text);
  for (const nlohmann::json& p : dh["near_parallel"]) {
    notes.push_back("The axes of " + p["joints"][0].get<std::string>() + " and " + p["joints"][1].get<std::string>() +
                    " are " + SignificantDigits(p["angle_rad"].get<double>() * 180 / M_PI) +
                    " deg from parallel: standard DH puts their common normal " +
                    Length(p["common_normal_distance_m"].get<double>()) +
                    " away (large d values that cancel). The table is exact but ill-conditioned: where the "
                    "controller allows, use " +
                    (urdf_written ? "robot.urdf" : "robot.json") + " or Hayati's beta instead.");
  }
  return notes;
}

// robot.urdf, when a URDF robot's calibrated URDF was not written (result.json "robot_urdf").
std::string UrdfNotWritten(const nlohmann::json& extra) {
  if (!extra.contains("robot_urdf") || extra["robot_urdf"].value("written", true)) return {};
  return "robot.urdf was not written: " + extra["robot_urdf"].value("reason", std::string()) +
         ". robot.json and joint_table.csv hold the calibrated values.";
}

bool UrdfWritten(const nlohmann::json& extra) {
  return extra.contains("robot_urdf") && extra["robot_urdf"].value("written", false);
}

// The last section: notes on the output files (robot.urdf, the optional DH export).
void AddOutputNotes(Report* r, const nlohmann::json& extra) {
  const std::string urdf = UrdfNotWritten(extra);
  if (urdf.empty() && !extra.contains("dh_table")) return;
  r->Heading(1, kOutputNotesHeading);
  if (!urdf.empty()) r->Paragraph(urdf, true);
  if (extra.contains("dh_table")) {
    for (const std::string& note : DhTableNotes(extra["dh_table"], UrdfWritten(extra))) r->Paragraph(note);
  }
}

// ---- The verdict, the report's first screen: what improved, how far to
// trust it, what the data could not determine, and the warnings by what they
// cost. Judged from the findings' own checks; the one limit added here (a
// held-out validation above sqrt(kMisfitAbove) x its prediction) is the
// misfit limit applied to held-out errors, and the report says so.

struct VerdictWarning {
  enum Cost { kInvalidates, kLimits, kOutput } cost;
  std::string status;  // a few words for the status line
  std::string text;    // the sentence
};

// The frames the datasets measure (their paths' end frames), by name.
std::vector<std::string> MeasuredFrames(const CalibrationProblem& job) {
  std::vector<std::string> names;
  for (const Dataset& d : job.datasets) {
    const KinematicPath* path = d.builder->MeasuredPath();
    if (path && path->to_frame() >= 0) names.push_back(job.model->frames[path->to_frame()].name);
  }
  return names;
}

bool Contains(const std::vector<std::string>& names, const std::string& name) {
  return std::find(names.begin(), names.end(), name) != names.end();
}

// The frames a user commands: those the datasets measure, then the named
// frames (tools, sensors, points, not a joint's own frame) a free value
// moves, in the frame table's order; never the reference frame itself.
std::vector<const FrameAccuracy*> CommandedFrames(const CalibrationProblem& job, const FrameAccuracyReport& fa) {
  const std::vector<std::string> measured = MeasuredFrames(job);
  std::vector<const FrameAccuracy*> out;
  for (bool first : {true, false}) {
    for (const FrameAccuracy& f : fa.frames) {
      if (f.name == fa.reference || Contains(measured, f.name) != first) continue;
      if (first || (f.moved && job.model->FrameIndex(f.name) >= 0)) out.push_back(&f);
    }
  }
  return out;
}

std::string PoseText(const FrameAccuracy& f, double position_m, double orientation_rad) {
  return f.point ? Length(position_m) : Length(position_m) + ", " + Angle(orientation_rad);
}

// "What improved": before -> after rms on the samples, per dataset when
// there are several, and on held-out configurations against a simulated truth.
std::string ImprovedSentence(const CalibrationProblem& job, const TrialResult& best) {
  const ErrorStats &b = best.before.all, &a = best.after.all;
  const std::vector<std::string> measured = MeasuredFrames(job);
  // A position kind measures its frame's position: name it.
  const bool position = job.datasets.size() == 1 && job.datasets[0].spec.kind == "position" && measured.size() == 1;
  std::string what = (position ? "the " + measured[0] + "'s position error" : std::string("the error")) + " over the " +
                     std::to_string(a.count) + " samples";
  if (job.datasets.size() == 1) {
    what += " of '" + job.datasets[0].spec.name + "' (" + job.datasets[0].spec.kind + ")";
  } else {
    what += " of " + std::to_string(job.datasets.size()) + " datasets";
  }
  const bool better = a.rms_m < b.rms_m;
  std::string s = better
                      ? "Calibration improved " + what + " from " + Length(b.rms_m) + " to " + Length(a.rms_m) + " rms"
                      : "Calibration did not improve " + what + ": " + Length(b.rms_m) + " rms before, " +
                            Length(a.rms_m) + " after";
  if (job.datasets.size() > 1) {
    std::string each;
    for (size_t d = 0; d < job.datasets.size(); ++d) {
      each += (d ? ", " : "") + job.datasets[d].spec.name + " " + Length(best.before.per_dataset[d].rms_m) + " → " +
              Length(best.after.per_dataset[d].rms_m);
    }
    s += " (" + each + ")";
  }
  if (best.after.has_held_out) {
    const ErrorStats &hb = best.before.held_out, &ha = best.after.held_out;
    s += std::string(ha.rms_m < hb.rms_m ? "; on " : "; but on ") + std::to_string(ha.count) +
         " held-out configurations against the simulated truth " + (ha.rms_m < hb.rms_m ? "from " : "it went from ") +
         Length(hb.rms_m) + " to " + Length(ha.rms_m) + (ha.rms_m < hb.rms_m ? "" : " (worse)");
  }
  return s + ".";
}

// One commanded frame (after its name): its predicted 1σ over the
// workspace and, on simulated data, its error against the truth there.
std::string FrameTrustText(const FrameAccuracy& f, const std::string& reference) {
  std::string s;
  if (!f.workspace.predicted) {
    s = "no predicted accuracy (no covariance)";
  } else {
    s = PoseText(f, f.workspace.position_std_m, f.workspace.orientation_std_rad) + " predicted over the workspace" +
        (f.prediction_complete ? "" : " (of the part the data see: not determined)");
  }
  if (f.workspace.has_truth) {
    s += "; against the simulated truth " +
         PoseText(f, f.workspace.nominal_position_m, f.workspace.nominal_orientation_rad) + " nominal → " +
         PoseText(f, f.workspace.calibrated_position_m, f.workspace.calibrated_orientation_rad) + " calibrated";
    if (f.workspace.predicted && f.prediction_complete && f.workspace.position_std_m > 0) {
      s += ", " + Fmt("%.1f", f.workspace.calibrated_position_m / f.workspace.position_std_m) + "× the predicted σ";
    }
    if (reference != "root" && f.root.workspace.has_truth) {
      s += "; in the robot's root frame " + Length(f.root.workspace.nominal_position_m) + " → " +
           Length(f.root.workspace.calibrated_position_m);
    }
  }
  return s + ".";
}

// The held-out validation of a split or cross-validation, in one sentence.
std::string ValidationItem(const ValidationResult& v) {
  const HeldOutStats& h = v.datasets.size() == 1 ? v.datasets[0] : v.all;
  std::string s = v.options.method == ValidationMethod::kSplit
                      ? "A split holding back " + Fmt("%.0f", 100 * v.options.fraction) + " % of the samples"
                      : std::to_string(v.options.folds) + "-fold cross-validation";
  s += ": held-out rms " + Length(h.rms_m) + " over " + std::to_string(h.samples) + " samples";
  if (std::isfinite(h.predicted_rms_m)) {
    s += " against " + Length(h.predicted_rms_m) + " predicted (measured / predicted " +
         Fmt("%.2f", h.rms_m / h.predicted_rms_m) + ")";
  }
  if (v.datasets.size() > 1) {
    std::string each;
    for (const HeldOutStats& d : v.datasets) {
      if (std::isfinite(d.predicted_rms_m))
        each += (each.empty() ? "" : ", ") + d.dataset + " " + Fmt("%.2f", d.rms_m / d.predicted_rms_m);
    }
    if (!each.empty()) s += "; per dataset " + each;
  }
  return s + ": [" + kValidationHeading + "](#" + Report::Anchor(kValidationHeading) + ").";
}

// The variance factor and what it says of the predicted σ.
std::string VarianceItem(const CovarianceReport& cov, const Misfit& m) {
  if (!cov.ok) return "No covariance, so no predicted accuracy: " + cov.message + ".";
  const std::string vf = "Variance factor " + SignificantDigits(cov.variance_factor);
  if (cov.scaled) return vf + ": the noise is not stated, so the covariance is scaled by it.";
  if (m.kind == Misfit::kTooLarge) {
    return vf + " (noise stated: about 1 expected): the residuals are " + Fmt("%.1f", std::sqrt(cov.variance_factor)) +
           "× the stated noise, so the predicted σ are too small by about that factor.";
  }
  if (m.kind == Misfit::kTooSmall) {
    return vf +
           " (noise stated: about 1 expected): the residuals are smaller than the stated noise, so the "
           "predicted σ are too large (or the model fits the noise).";
  }
  return vf + " (noise stated: about 1 expected; within " + Fmt("%.1f", kMisfitBelow) + "–" +
         Fmt("%.0f", kMisfitAbove) + "): the residuals match the stated noise.";
}

std::string OutlierItem(const std::vector<SampleResidual>& residuals, const OutlierList& o) {
  const size_t k = o.judged.size();
  std::string s =
      (k == 0 ? std::string("No sample") : std::to_string(k) + " of " + std::to_string(residuals.size()) + " samples") +
      (k == 1   ? " judged an outlier"
       : k == 0 ? " judged an outlier"
                : " judged outliers") +
      " (beyond the 1-in-1000 level of the stated noise; about " + Fmt("%.2g", 0.001 * residuals.size()) +
      " expected by chance)";
  if (o.known) {
    s += "; the simulation made " + std::to_string(o.known_count) + " wrong samples, " + std::to_string(o.found) +
         " of them found";
  }
  return s + ": [" + kOutliersHeading + "](#" + Report::Anchor(kOutliersHeading) + ").";
}

// The frames the data do not determine, by name ("(position)" or
// "(orientation)" when only that part is not).
std::vector<std::string> UndeterminedNames(const FrameAccuracyReport& fa) {
  std::vector<std::string> names;
  for (const FrameAccuracy& f : fa.frames) {
    if (!f.moved || (f.position_determined && f.orientation_determined)) continue;
    names.push_back(f.name + (f.position_determined      ? " (orientation)"
                              : f.orientation_determined ? " (position)"
                                                         : ""));
  }
  return names;
}

std::string Joined(const std::vector<std::string>& items, const std::string& separator = ", ") {
  std::string out;
  for (size_t i = 0; i < items.size(); ++i) out += (i ? separator : "") + items[i];
  return out;
}

std::string LinkTo(const std::string& heading) { return "[" + heading + "](#" + Report::Anchor(heading) + ")"; }

// "What the data could not determine": the unseen combinations, what
// auto_fix held, the weakly seen ones, and the frames they leave undetermined.
std::string UndeterminedSentence(const AnalyzedRun& analyzed, const FrameAccuracyReport& fa) {
  const Identifiability& id = analyzed.at_solution.identifiability;
  const int free = static_cast<int>(id.columns.size()), unseen = free - id.rank;
  std::string s = unseen == 0 ? "The data determine every one of the " + std::to_string(free) + " free values"
                              : "The data could not determine " + std::to_string(unseen) + " combination" +
                                    (unseen == 1 ? "" : "s") + " of the " + std::to_string(free) + " free values (" +
                                    LinkTo(kNotIdentifiableHeading) + ")";
  if (!analyzed.auto_fixed.empty()) {
    s += "; auto_fix held " + std::to_string(analyzed.auto_fixed.size()) +
         (analyzed.auto_fixed.size() == 1 ? " value at its initial value" : " values at their initial values") +
         " so that the fit does not wander where the data cannot see";
  }
  if (!id.weakly_identifiable.empty()) {
    s += "; " + std::to_string(id.weakly_identifiable.size()) + " more " +
         (id.weakly_identifiable.size() == 1 ? "is" : "are") + " only weakly determined (" +
         LinkTo(kWeaklyIdentifiableHeading) + ")";
  }
  const std::vector<std::string> names = UndeterminedNames(fa);
  if (names.empty()) return s + ". Every frame's pose is determined by these data.";
  return s + ". " + (unseen == 0 ? "" : "Because of them ") + std::to_string(names.size()) +
         (names.size() == 1 ? " frame is" : " frames are") + " not determined: " + Joined(names) +
         (names.size() == 1 ? "; its calibrated pose" : "; the calibrated pose of each") +
         " is the nominal one plus a part the data cannot see (" + LinkTo(kFrameHeading) + ").";
}

// What invalidates the result: not converged, implausible, worse than the
// nominal model on held-out data or for a commanded frame against the truth,
// a held-out validation far above its prediction.
void InvalidatingWarnings(const CalibrationProblem& job,
                          const AnalyzedRun& analyzed,
                          const RunFindings& f,
                          std::vector<VerdictWarning>* out) {
  const TrialResult& best = analyzed.run.trials[analyzed.run.best];
  if (!best.converged)
    out->push_back(
        {VerdictWarning::kInvalidates, "not converged", "The best start did not converge (" + best.termination + ")."});
  if (!f.plausibility.ok()) {
    const std::vector<std::string>& why = f.plausibility.reasons;
    out->push_back(
        {VerdictWarning::kInvalidates,
         "implausible result",
         std::string(f.plausibility.accepted ? "Implausible result, accepted by the job (\"accept_implausible\": true)"
                                             : "Implausible result (the run exits 1 and robot.urdf is not written)") +
             (why.empty() ? std::string(".")
                          : ": " + why.front() +
                                (why.size() > 1 ? "; and " + std::to_string(why.size() - 1) + " more reason(s)" : "") +
                                " (" + LinkTo("The run") + ").")});
  }
  if (best.after.has_held_out && !(best.after.held_out.rms_m < best.before.held_out.rms_m)) {
    out->push_back({VerdictWarning::kInvalidates,
                    "worse than nominal on held-out data",
                    "On held-out configurations the calibrated model is further from the simulated truth than the "
                    "nominal one: " +
                        Length(best.before.held_out.rms_m) + " → " + Length(best.after.held_out.rms_m) + " rms."});
  }
  std::vector<std::string> worse;
  for (const FrameAccuracy* c : CommandedFrames(job, f.frames)) {
    const RegionAccuracy& w = c->workspace;
    if (w.has_truth && w.calibrated_position_m > w.nominal_position_m) {
      worse.push_back(c->name + " " + Length(w.nominal_position_m) + " → " + Length(w.calibrated_position_m));
    }
  }
  if (!worse.empty()) {
    out->push_back({VerdictWarning::kInvalidates,
                    "frames worse than nominal against the truth",
                    "Against the simulated truth the calibrated model places commanded frames worse than the nominal "
                    "one over the workspace (position rms): " +
                        Joined(worse) + "."});
  }
  if (f.validation) {
    const double limit = std::sqrt(kMisfitAbove);
    std::vector<std::string> failing;
    for (const HeldOutStats& h : f.validation->datasets) {
      if (std::isfinite(h.predicted_rms_m) && h.rms_m > limit * h.predicted_rms_m)
        failing.push_back(h.dataset + " " + Fmt("%.2f", h.rms_m / h.predicted_rms_m) + "×");
    }
    if (!failing.empty()) {
      out->push_back({VerdictWarning::kInvalidates,
                      "held-out validation fails",
                      "Held-out validation fails: the held-out error is above √" + Fmt("%.0f", kMisfitAbove) +
                          " times what the covariance predicts (the misfit limit on the variance factor, applied to "
                          "held-out errors) for " +
                          Joined(failing) + ": the model does not carry to new configurations as predicted."});
    }
  }
}

// What limits the result (a misfit, frames not determined, extrapolation,
// no covariance, robot files not written), then notes on the optional files.
void LimitingWarnings(const RunFindings& f,
                      const AnalyzedRun& analyzed,
                      const nlohmann::json& extra,
                      std::vector<VerdictWarning>* out) {
  const CovarianceReport& cov = analyzed.at_solution.covariance;
  if (f.misfit.kind != Misfit::kNone && f.plausibility.ok()) {  // else among the implausible's reasons
    out->push_back({VerdictWarning::kLimits,
                    "variance factor " + SignificantDigits(f.misfit.variance_factor),
                    VarianceItem(cov, f.misfit)});
  }
  if (!cov.ok) out->push_back({VerdictWarning::kLimits, "no covariance", VarianceItem(cov, f.misfit)});
  const std::vector<std::string> names = UndeterminedNames(f.frames);
  if (!names.empty()) {
    out->push_back({VerdictWarning::kLimits,
                    std::to_string(names.size()) + (names.size() == 1 ? " frame" : " frames") + " not determined",
                    std::to_string(names.size()) + (names.size() == 1 ? " frame is" : " frames are") +
                        " not determined by these data (named above): a predicted accuracy covers only the part "
                        "the data see (" +
                        LinkTo(kFrameHeading) + ")."});
  }
  for (const std::string& e : f.frames.extrapolation) {
    out->push_back({VerdictWarning::kLimits, "accuracy extrapolated to the workspace", Capitalized(e) + "."});
  }
  if (extra.contains("robot_json_not_written")) {
    out->push_back({VerdictWarning::kLimits,
                    "robot.json not written",
                    "robot.json was not written: a calibrated value lies beyond what a robot file holds; result.json "
                    "holds the values (\"robot_json_not_written\" says which)."});
  }
  const std::string urdf = UrdfNotWritten(extra);
  if (!urdf.empty() && f.plausibility.ok()) out->push_back({VerdictWarning::kLimits, "robot.urdf not written", urdf});
  if (extra.contains("dh_table") && extra["dh_table"].value("written", false)) {
    const nlohmann::json& dh = extra["dh_table"];
    const double farthest = FarthestCommonNormal(dh);
    std::vector<std::string> notes;
    if (!dh.value("robot_dh_json_not_written", std::string()).empty()) notes.push_back("robot_dh.json is not written");
    if (farthest > 0)
      notes.push_back("dh_table.csv is ill-conditioned (common normals up to " + Length(farthest) + " away)");
    if (!notes.empty()) {
      out->push_back(
          {VerdictWarning::kOutput,
           "",
           "Optional standard-DH export: " + Joined(notes, "; ") + " (" + LinkTo(kOutputNotesHeading) + ")."});
    }
  }
}

// The commanded frames' accuracy, the validation, the variance factor and the outliers.
std::vector<std::string> TrustItems(const CalibrationProblem& job, const AnalyzedRun& analyzed, const RunFindings& f) {
  constexpr size_t kShown = 6;
  const std::vector<std::string> measured = MeasuredFrames(job);
  const std::vector<const FrameAccuracy*> frames = CommandedFrames(job, f.frames);
  std::vector<std::pair<std::string, std::string>> shown;  // names, what they share
  for (size_t k = 0; k < std::min(kShown, frames.size()); ++k) {
    const std::string name = frames[k]->name + (Contains(measured, frames[k]->name) ? " (measured)" : "");
    const std::string text = FrameTrustText(*frames[k], f.frames.reference);
    if (!shown.empty() && shown.back().second == text) {
      shown.back().first += ", " + name;  // frames that sit together (flange, tool0)
    } else {
      shown.push_back({name, text});
    }
  }
  std::vector<std::string> items;
  for (const auto& [names, text] : shown) items.push_back(names + ": " + text);
  if (frames.size() > kShown) {
    items.push_back(std::to_string(frames.size() - kShown) + " more frames: " + LinkTo(kFrameHeading) + ".");
  }
  if (f.validation) items.push_back(ValidationItem(*f.validation));
  items.push_back(VarianceItem(analyzed.at_solution.covariance, f.misfit));
  items.push_back(OutlierItem(f.residuals, f.outliers));
  return items;
}

void AddStatus(Report* r, const std::vector<VerdictWarning>& warnings) {
  std::vector<std::string> bad, care;
  for (const VerdictWarning& w : warnings) {
    if (w.cost == VerdictWarning::kInvalidates) bad.push_back(w.status);
    if (w.cost == VerdictWarning::kLimits) care.push_back(w.status);
  }
  if (!bad.empty()) {
    r->Status("Status: not usable: " + Joined(bad, "; ") + ".", Report::Tone::kBad);
  } else if (!care.empty()) {
    r->Status("Status: usable with care: " + Joined(care, "; ") + ".", Report::Tone::kCaution);
  } else {
    r->Status("Status: usable.", Report::Tone::kGood);
  }
}

// The first section: a status, then what improved, how far to trust it,
// what the data could not determine, and the warnings by what they cost.
void AddVerdict(Report* r,
                const CalibrationProblem& job,
                const AnalyzedRun& analyzed,
                const RunFindings& f,
                const nlohmann::json& extra) {
  std::vector<VerdictWarning> warnings;
  InvalidatingWarnings(job, analyzed, f, &warnings);
  LimitingWarnings(f, analyzed, extra, &warnings);
  r->Heading(1, kVerdictHeading);
  AddStatus(r, warnings);
  r->Paragraph("**What improved.** " + ImprovedSentence(job, analyzed.run.trials[analyzed.run.best]));
  r->Paragraph("**How far to trust it** (poses in the frame of " +
               (f.frames.reference == "root" ? std::string("the robot's root") : "'" + f.frames.reference + "'") +
               "; 1σ predicted by the covariance):");
  r->List(TrustItems(job, analyzed, f));
  r->Paragraph("**What the data could not determine.** " + UndeterminedSentence(analyzed, f.frames));
  if (!warnings.empty()) {
    r->Paragraph(
        "**Warnings** (what invalidates the result first, then what limits it, then notes on optional files):");
    std::vector<std::string> rest;
    for (const VerdictWarning& w : warnings) {
      if (w.cost == VerdictWarning::kInvalidates) r->Paragraph(w.text, true);
    }
    for (auto cost : {VerdictWarning::kLimits, VerdictWarning::kOutput}) {
      for (const VerdictWarning& w : warnings) {
        if (w.cost == cost) rest.push_back(w.text);
      }
    }
    if (!rest.empty()) r->List(rest);
  }
  r->Paragraph(
      "The status follows the checks above, no other threshold: not usable when one that invalidates the result "
      "fails (implausible, not converged, worse than the nominal model on held-out data or for a commanded frame "
      "against the truth, held-out validation above √" +
      Fmt("%.0f", kMisfitAbove) +
      " × its prediction); usable with care when one limits it (a variance factor outside " +
      Fmt("%.1f", kMisfitBelow) + "–" + Fmt("%.0f", kMisfitAbove) +
      " with the noise stated, frames not determined, accuracy extrapolated to the workspace, no covariance, a robot "
      "file not written).");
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
  const size_t shown = std::min<size_t>(10, order.size());
  std::vector<double> errors;
  for (size_t k = 0; k < shown; ++k)
    errors.insert(errors.end(), {residuals[order[k]].before_m, residuals[order[k]].after_m});
  const DisplayUnit u = ColumnUnit(errors);
  std::vector<std::vector<std::string>> rows;
  for (size_t k = 0; k < shown; ++k) {
    const SampleResidual& s = residuals[order[k]];
    rows.push_back({job.datasets[s.dataset].spec.name,
                    std::to_string(s.sample),
                    In(u, s.before_m),
                    In(u, s.after_m),
                    Fmt("%.2f", s.whitened)});
  }
  const std::string unit = std::string(" [") + u.name + "]";
  r->Table({"dataset", "sample", "error before" + unit, "error after" + unit, "whitened norm after"}, rows);
  r->Paragraph(
      "Whitened norm |W r|: the sample's residual in units of its stated noise (for a point, |r|² follows χ² with 3 "
      "degrees of freedom: above 3.4 for 1 sample in 100, above 4.0 for 1 in 1000). Every sample: residuals.csv.");
}

// In the order a user reads: the verdict, what the run was, every frame's
// accuracy, the errors and their validation, outliers, parameters,
// identifiability, and last the notes on the output files.
Report RunReport(const CalibrationProblem& job,
                 const AnalyzedRun& analyzed,
                 const ReportPlots& plots,
                 const RunFindings& findings,
                 const nlohmann::json& extra) {
  const RunResult& result = analyzed.run;
  const TrialResult& best = result.trials[result.best];
  Report r("Calibration report: " + job.name);
  AddVerdict(&r, job, analyzed, findings, extra);
  if (!plots.files.empty()) {
    r.Paragraph("**Pictures** of each sample's error where it was measured (before and after), of the samples that "
                "carry the information (their leverage) and of the predicted accuracy over the workspace: [" +
                std::string(kPicturesHeading) + "](#" + Report::Anchor(kPicturesHeading) + ").");
  }
  r.Heading(1, "The run");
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
  if (findings.validation) AddValidation(&r, *findings.validation);
  AddRegionSection(&r, findings, plots);
  if (extra.contains("evaluation")) AddEvaluationTable(&r, extra["evaluation"]);
  AddStartsSection(&r, result);
  AddWorstSamples(&r, job, findings.residuals);
  AddOutliers(&r, job, findings.residuals, findings.outliers);
  AddParameterSection(&r, job, analyzed, findings);
  AddIdentifiabilitySection(
      &r, analyzed.at_solution.identifiability, analyzed.at_solution.covariance, analyzed.auto_fixed, plots);
  AddContributions(&r, analyzed.at_solution.identifiability, findings.contributions);
  AddOutputNotes(&r, extra);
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
