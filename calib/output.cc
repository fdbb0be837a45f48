#include "calib/output.h"

#include <unistd.h>

#include <cmath>
#include <map>
#include <cstdio>
#include <sstream>

#include "calib/json_util.h"
#include "calib/robot_io.h"

namespace calib {
namespace {

nlohmann::json MetricsJson(const Calibration& cal, const Metrics& m) {
  nlohmann::json j = ToJson(m.all);
  nlohmann::json per = nlohmann::json::object();
  for (size_t d = 0; d < m.per_dataset.size(); ++d) {
    per[cal.job().datasets[d].name] = ToJson(m.per_dataset[d]);
  }
  j["per_dataset"] = per;
  if (m.has_held_out) j["held_out"] = ToJson(m.held_out);
  if (m.has_truth) {
    j["parameter_error"] = {{"length_rms_m", m.length_error_rms_m},
                            {"angle_rms_rad", m.angle_error_rms_rad}};
  }
  return j;
}

std::string Fmt(const char* format, double x) {
  char buf[64];
  std::snprintf(buf, sizeof buf, format, x);
  return buf;
}

// Standard deviation of each covariance parameter by name.
std::map<std::string, double> StdByName(const CovarianceReport& cov) {
  std::map<std::string, double> out;
  if (!cov.ok) return out;
  for (size_t i = 0; i < cov.parameters.size(); ++i) out[cov.parameters[i]] = cov.std[i];
  return out;
}

}  // namespace

nlohmann::json ResultJson(const Calibration& cal, const AnalyzedRun& analyzed) {
  const RunResult& result = analyzed.run;
  const Job& job = cal.job();
  const std::map<std::string, double> std_by_name = StdByName(analyzed.at_solution.covariance);
  const TrialResult& best = result.trials[result.best];
  const RobotModel* truth = cal.truth();
  nlohmann::json out;
  out["job"] = {{"name", job.name}, {"file", job.file.string()}, {"robot", job.robot_file.string()}};
  out["parameters"] = nlohmann::json::array();
  for (size_t j = 0; j < job.nominal.joints.size(); ++j) {
    for (int c = 0; c < kDhSize; ++c) {
      nlohmann::json p = {{"name", ParameterSet::Name(job.nominal, static_cast<int>(j), c)},
                          {"nominal", job.nominal.joints[j].dh[c]},
                          {"initial", best.initial[j][c]},
                          {"final", best.final[j][c]},
                          {"free", job.parameters.free[j][c]},
                          {"estimated", analyzed.solved_set.free[j][c] && result.observed[j][c]},
                          {"observed", result.observed[j][c]}};
      if (truth) p["truth"] = truth->joints[j].dh[c];
      auto sd = std_by_name.find(p["name"].get<std::string>());
      if (sd != std_by_name.end()) p["std"] = sd->second;
      out["parameters"].push_back(p);
    }
  }
  out["metrics"] = {{"before", MetricsJson(cal, best.before)}, {"after", MetricsJson(cal, best.after)}};
  out["trials"] = nlohmann::json::array();
  for (size_t t = 0; t < result.trials.size(); ++t) {
    const TrialResult& r = result.trials[t];
    nlohmann::json finals = nlohmann::json::object();
    for (size_t j = 0; j < job.nominal.joints.size(); ++j) {
      for (int c = 0; c < kDhSize; ++c) {
        if (analyzed.solved_set.free[j][c] && result.observed[j][c]) {
          finals[ParameterSet::Name(job.nominal, static_cast<int>(j), c)] = r.final[j][c];
        }
      }
    }
    out["trials"].push_back({{"index", t},
                             {"final_parameters", finals},
                             {"before", MetricsJson(cal, r.before)},
                             {"after", MetricsJson(cal, r.after)},
                             {"initial_cost", r.initial_cost},
                             {"final_cost", r.final_cost},
                             {"iterations", r.iterations},
                             {"termination", r.termination},
                             {"converged", r.converged},
                             {"time_s", r.time_s}});
  }
  out["best_trial"] = result.best;
  out["solver"] = {{"iterations", best.iterations},
                   {"termination", best.termination},
                   {"message", best.message},
                   {"time_s", best.time_s},
                   {"initial_cost", best.initial_cost},
                   {"final_cost", best.final_cost},
                   {"num_residuals", result.num_residuals},
                   {"num_free_parameters", job.parameters.NumFree()},
                   {"linear_solver", job.solver.linear_solver},
                   {"trust_region_strategy", job.solver.trust_region_strategy}};
  out["datasets"] = nlohmann::json::array();
  for (size_t d = 0; d < cal.builders().size(); ++d) {
    const ProblemBuilder& b = *cal.builders()[d];
    nlohmann::json path = nlohmann::json::array();
    for (const PathJoint& pj : b.path()) {
      path.push_back({{"joint", job.nominal.joints[pj.joint].name}, {"reversed", pj.reversed}});
    }
    out["datasets"].push_back({{"name", job.datasets[d].name},
                               {"kind", b.kind()},
                               {"path", job.datasets[d].path.string()},
                               {"samples", b.num_samples()},
                               {"sigma_m", b.sigma_m()},
                               {"loss", job.datasets[d].loss.type},
                               {"chain", path},
                               {"metadata", b.metadata()}});
  }
  const Identifiability& id = analyzed.at_solution.identifiability;
  nlohmann::json dependent = nlohmann::json::array();
  for (const DependentParameter& d : id.dependents) dependent.push_back(d.name);
  out["identifiability"] = {{"num_parameters", id.columns.size()},
                            {"rank", id.rank},
                            {"rank_deficient", id.rank < static_cast<int>(id.columns.size())},
                            {"dependent", dependent},
                            {"auto_fixed", analyzed.auto_fixed},
                            {"file", "identifiability.json"}};
  out["perturbation"] = {{"fraction", job.perturbation.fraction},
                         {"trials", job.perturbation.trials},
                         {"seed", job.perturbation.seed}};
  return out;
}

std::string ReportMarkdown(const Calibration& cal, const AnalyzedRun& analyzed) {
  const RunResult& result = analyzed.run;
  const Job& job = cal.job();
  const std::map<std::string, double> std_by_name = StdByName(analyzed.at_solution.covariance);
  const TrialResult& best = result.trials[result.best];
  const RobotModel* truth = cal.truth();
  std::ostringstream md;
  md << "# Calibration report: " << job.name << "\n\n";
  if (!job.description.empty()) md << job.description << "\n\n";
  md << "Robot `" << job.nominal.name << "`, " << job.parameters.NumFree() << " free parameters, "
     << result.num_residuals << " residuals, " << result.trials.size() << " start(s); best start "
     << result.best + 1 << ": " << best.termination << " after " << best.iterations
     << " iterations in " << Fmt("%.3f", best.time_s) << " s.\n\n";
  md << "## End-effector error [m]\n\n| set | mean | rms | median | max |\n|---|---|---|---|---|\n";
  auto row = [&](const std::string& name, const ErrorStats& s) {
    md << "| " << name << " | " << Fmt("%.5f", s.mean_m) << " | " << Fmt("%.5f", s.rms_m) << " | "
       << Fmt("%.5f", s.median_m) << " | " << Fmt("%.5f", s.max_m) << " |\n";
  };
  row("samples, before", best.before.all);
  row("samples, after", best.after.all);
  if (best.after.has_held_out) {
    row("held-out vs truth, before", best.before.held_out);
    row("held-out vs truth, after", best.after.held_out);
  }
  if (result.trials.size() > 1) {
    md << "\n## Starts\n\n| start | before mean [m] | after mean [m] | termination | iterations |\n"
          "|---|---|---|---|---|\n";
    for (size_t t = 0; t < result.trials.size(); ++t) {
      const TrialResult& r = result.trials[t];
      md << "| " << t + 1 << " | " << Fmt("%.5f", r.before.all.mean_m) << " | "
         << Fmt("%.5f", r.after.all.mean_m) << " | " << r.termination << " | " << r.iterations << " |\n";
    }
  }
  md << "\n## Parameters (free and read by a dataset)\n\n| name | nominal | initial | final ± std | change |"
     << (truth ? " truth | final - truth |" : "") << "\n|---|---|---|---|---|" << (truth ? "---|---|" : "")
     << "\n";
  for (size_t j = 0; j < job.nominal.joints.size(); ++j) {
    for (int c = 0; c < kDhSize; ++c) {
      if (!job.parameters.free[j][c] || !result.observed[j][c]) continue;
      const double nominal = job.nominal.joints[j].dh[c];
      md << "| " << ParameterSet::Name(job.nominal, static_cast<int>(j), c) << " | "
         << Fmt("%.5f", nominal) << " | " << Fmt("%.5f", best.initial[j][c]) << " | "
         << Fmt("%.5f", best.final[j][c]);
      const std::string name = ParameterSet::Name(job.nominal, static_cast<int>(j), c);
      auto sd = std_by_name.find(name);
      if (sd != std_by_name.end()) {
        md << " ± " << Fmt("%.5f", sd->second);
      } else if (!analyzed.solved_set.free[j][c]) {
        md << " (fixed: dependent)";
      } else {
        md << " (not identifiable)";
      }
      md << " | " << Fmt("%+.5f", best.final[j][c] - nominal) << " |";
      if (truth) {
        md << " " << Fmt("%.5f", truth->joints[j].dh[c]) << " | "
           << Fmt("%+.5f", best.final[j][c] - truth->joints[j].dh[c]) << " |";
      }
      md << "\n";
    }
  }
  md << "\nLengths in m, angles in rad. Standard deviations are those of the identifiable set "
        "(dependent values held fixed); values marked not identifiable moved along combinations the data "
        "cannot see and mean nothing on their own.\n\n";
  md << IdentifiabilityMarkdown(analyzed.at_solution.identifiability, analyzed.at_solution.covariance,
                                analyzed.auto_fixed);
  return md.str();
}

void WriteFolderAtomically(const std::filesystem::path& out_dir,
                           const std::function<void(const std::filesystem::path&)>& write) {
  namespace fs = std::filesystem;
  const fs::path parent = out_dir.has_parent_path() ? out_dir.parent_path() : fs::path(".");
  fs::create_directories(parent);
  const fs::path tmp = parent / (out_dir.filename().string() + ".partial-" + std::to_string(getpid()));
  fs::remove_all(tmp);
  fs::create_directory(tmp);
  try {
    write(tmp);
    fs::remove_all(out_dir);
    fs::rename(tmp, out_dir);
  } catch (...) {
    fs::remove_all(tmp);
    throw;
  }
}

void WriteRunOutputs(const Calibration& cal, const AnalyzedRun& run, const std::filesystem::path& out_dir) {
  WriteFolderAtomically(out_dir, [&](const std::filesystem::path& dir) {
    WriteTextFile(dir / "result.json", ResultJson(cal, run).dump(1) + "\n");
    WriteTextFile(dir / "identifiability.json",
                  IdentifiabilityJson(run.at_solution.identifiability, run.at_solution.covariance, run.auto_fixed)
                          .dump(1) + "\n");
    RobotModel calibrated = cal.WithValues(run.run.trials[run.run.best].final);
    calibrated.description = "Calibrated by job '" + cal.job().name + "' from " + cal.job().nominal.name +
                             ". " + cal.job().nominal.description;
    SaveRobotModel(calibrated, dir / "robot.json");
    WriteTextFile(dir / "report.md", ReportMarkdown(cal, run));
  });
}

void WriteAnalysisOutputs(const Calibration& cal, const Analysis& analysis, const std::filesystem::path& out_dir) {
  WriteFolderAtomically(out_dir, [&](const std::filesystem::path& dir) {
    WriteTextFile(dir / "identifiability.json",
                  IdentifiabilityJson(analysis.identifiability, analysis.covariance, {}).dump(1) + "\n");
    std::ostringstream md;
    md << "# Identifiability analysis: " << cal.job().name << "\n\n";
    if (!cal.job().description.empty()) md << cal.job().description << "\n\n";
    md << "At the job's initial (nominal) values of robot `" << cal.job().nominal.name
       << "`, before any fit. The covariance uses the stated measurement noise.\n\n";
    md << IdentifiabilityMarkdown(analysis.identifiability, analysis.covariance, {});
    WriteTextFile(dir / "report.md", md.str());
  });
}

}  // namespace calib
