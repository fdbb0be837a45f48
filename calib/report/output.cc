// The files of a run, of `calib analyze` and of `calib evaluate`, written into a folder the caller provides.
#include "calib/report/output_parts.h"

#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <limits>
#include <map>
#include <sstream>

#include "calib/analysis/monte_carlo.h"
#include "calib/report/pictures.h"
#include "calib/report/svg.h"
#include "datasets/io/csv.h"
#include "datasets/io/input_files.h"
#include "datasets/io/json_reader.h"
#include "datasets/io/robot_io.h"
#include "datasets/io/urdf_io.h"
#include "models/base/format.h"
#include "models/dh_conversion.h"

namespace calib {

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

void WriteSamplesCsv(const CalibrationProblem& job, const RunFindings& f, const std::filesystem::path& file) {
  std::vector<std::vector<std::string>> rows;
  for (size_t i = 0; i < f.residuals.size() && i < f.leverage.size() && i < f.places.size(); ++i) {
    const SampleResidual& s = f.residuals[i];
    rows.push_back({job.datasets[s.dataset].spec.name, std::to_string(s.sample), Fmt("%.6f", f.leverage[i])});
    for (int k = 0; k < 3; ++k) rows.back().push_back(f.places[i].located ? Fmt("%.6f", f.places[i].position_m[k]) : "");
  }
  WriteCsv(file,
           {"dataset", "sample", "leverage", "x_m", "y_m", "z_m"},
           rows,
           "per sample (as residuals.csv): its leverage on the identifiable set (they sum to the rank) and its "
           "measured point in the robot's root frame [m] (empty: the kind measures no point at a path's end)");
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

namespace {

// The calibrated URDF for a URDF robot, checked by reading it back (empty
// when not written: implausible, or it would not read back; `more` and
// `warnings` say why, and the other outputs stay).
std::string CalibratedUrdf(const CalibrationProblem& job,
                           const RobotModel& calibrated,
                           const PlausibilityCheck& plausible,
                           nlohmann::json* more,
                           std::vector<std::string>* warnings) {
  std::string urdf;
  if (IsUrdfFile(job.robot_file) && !plausible.ok() && !plausible.accepted) {
    (*more)["robot_urdf"] = {{"written", false},
                             {"file", ""},
                             {"reason", "the result is implausible (see plausibility); \"accept_implausible\": true "
                                        "writes it anyway"}};
  } else if (IsUrdfFile(job.robot_file)) {
    std::string why;
    urdf = CheckedCalibratedUrdf(ReadInputFile(job.robot_file), job.robot_file.string(), calibrated, &why);
    (*more)["robot_urdf"] = {{"written", !urdf.empty()}, {"file", urdf.empty() ? "" : "robot.urdf"}, {"reason", why}};
    if (urdf.empty()) {
      warnings->push_back("robot.urdf not written: " + why +
                          " (robot.json and joint_table.csv hold the calibrated values)");
    }
  }
  return urdf;
}

// The calibrated and the nominal model as robot files, each only when it
// reads back (an accepted implausible result may put a set-up frame beyond
// 100 m); `*_problem` says why not.
struct RobotFiles {
  RobotModel calibrated, nominal;
  std::string robot_problem, nominal_problem;
};

RobotFiles MakeRobotFiles(const CalibrationProblem& job,
                          const TrialResult& best,
                          nlohmann::json* more,
                          std::vector<std::string>* warnings) {
  RobotFiles f{ModelWithValues(job, best.final), ModelWithValues(job, job.initial), {}, {}};
  f.calibrated.description =
      "Calibrated by job '" + job.name + "' from " + job.model->name + ". " + job.model->description;
  f.nominal.description = "Nominal model of job '" + job.name +
                          "' (the robot with the job's frames, at the values the fit "
                          "started from). " +
                          job.model->description;
  f.robot_problem = RobotFileProblem(f.calibrated, "robot.json");
  f.nominal_problem = RobotFileProblem(f.nominal, "nominal_robot.json");
  for (const std::string& p : {f.robot_problem, f.nominal_problem}) {
    if (!p.empty()) warnings->push_back("not written, it would not read back: " + p + " (result.json holds the values)");
  }
  if (!f.robot_problem.empty()) (*more)["robot_json_not_written"] = f.robot_problem;
  if (!f.nominal_problem.empty()) (*more)["nominal_robot_json_not_written"] = f.nominal_problem;
  return f;
}

// The report's plots (unless --noplots), with the residuals by region when
// the data have regions, and the pictures of where things are (into `pictures`).
ReportPlots DrawRunPlots(const CalibrationProblem& job,
                         const AnalyzedRun& run,
                         const RunFindings& findings,
                         const std::filesystem::path& dir,
                         bool plots_wanted,
                         Report* pictures) {
  std::vector<double> before, after;
  for (const SampleResidual& s : findings.residuals) {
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
  if (plots_wanted) {
    std::vector<std::string> notes;
    const std::vector<Picture> drawn = DrawRunPictures(job, run, findings, dir, &notes);
    *pictures = PicturesSection(drawn, notes);
  }
  return plots;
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
  std::vector<std::string> warnings, robot_warnings;
  nlohmann::json more = extra;
  const RobotFiles robot = MakeRobotFiles(job, best, &more, &robot_warnings);
  const std::string urdf = CalibratedUrdf(job, robot.calibrated, findings.plausibility, &more, &warnings);
  warnings.insert(warnings.end(), robot_warnings.begin(), robot_warnings.end());  // after the URDF's, as listed
  // Models not in standard DH are also written as a standard DH table.
  const DhTables dh = ConvertedDh(*job.model, robot.calibrated);
  if (dh.wanted) more["dh_table"] = DhTableJson(dh);
  const std::string undetermined = UndeterminedFramesLine(findings.frames);
  if (!undetermined.empty()) warnings.push_back(undetermined);
  for (const std::string& e : findings.frames.extrapolation) warnings.push_back(e);
  nlohmann::json result = ResultJson(job, run, findings);
  result.update(more);
  // Each sample's leverage (dataset and sample order, as residuals.csv): they sum to the rank.
  result["sample_leverage"] = findings.leverage;
  WriteJsonFile(dir / "result.json", result);
  for (const auto& [name, json] : files) WriteJsonFile(dir / name, json);
  WriteJsonFile(
      dir / "identifiability.json",
      IdentifiabilityJson(run.at_solution.identifiability, run.at_solution.covariance, run.auto_fixed));
  if (robot.robot_problem.empty()) SaveRobotModel(robot.calibrated, dir / "robot.json");
  // The model the fit started from, with the job's set-up frames (and the
  // registration the data guessed): what `calib correct --nominal` and
  // `calib evaluate` compare the calibrated one with.
  if (robot.nominal_problem.empty()) SaveRobotModel(robot.nominal, dir / "nominal_robot.json");
  WriteTextFile(dir / "joint_table.csv", JointTableCsv(*job.model, robot.calibrated));
  if (!urdf.empty()) WriteTextFile(dir / "robot.urdf", urdf);
  if (dh.nominal.ok && dh.calibrated.ok) {
    WriteTextFile(dir / "dh_table.csv", JointTableCsv(dh.nominal.model, dh.calibrated.model));
    if (dh.model_file_reason.empty()) SaveRobotModel(dh.calibrated.model, dir / "robot_dh.json");
  }
  Report pictures("");
  const ReportPlots plots = DrawRunPlots(job, run, findings, dir, plots_wanted, &pictures);
  WriteResidualsCsv(job, findings.residuals, dir / "residuals.csv");
  WriteSamplesCsv(job, findings, dir / "leverage.csv");
  Report report = RunReport(job, run, plots, findings, more);
  report.Append(pictures);
  WriteTextFile(dir / "report.md", report.Markdown());
  WriteTextFile(dir / "report.html", report.Html(dir));
  return {warnings, FrameAccuracyLines(findings.frames), findings.plausibility};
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
