// `calib run JOB.json --out DIR`: the calibration itself. Load, fit from every
// start, analyse the solution, let the job's protocols add to it
// (run_extension.h), check it on held-out data and write the run folder.
#include <cstdio>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "calib/analysis/analysis.h"
#include "calib/analysis/validation.h"
#include "calib/cli/cli_flags.h"
#include "calib/cli/cli_util.h"
#include "calib/cli/command.h"
#include "calib/cli/run_extension.h"
#include "calib/engine/job.h"
#include "calib/report/output.h"
#include "datasets/io/output_folder.h"
#include "models/base/quantity.h"

namespace calib::cli {
namespace {

constexpr const char* kRunUsage = "calib run JOB.json --out DIR [--noplots] [--quiet]";

// No start converged: why each ended, exit 1.
int ReportNoConvergence(const std::string& job_file, const calib::RunResult& result) {
  std::fprintf(stderr, "error: %s: no start converged. Nothing written.\n", job_file.c_str());
  for (size_t k = 0; k < result.trials.size(); ++k) {
    const calib::TrialResult& t = result.trials[k];
    std::fprintf(stderr,
                 "  start %zu: %s after %d iterations (%s)%s%s\n",
                 k + 1,
                 t.termination.c_str(),
                 t.iterations,
                 t.message.c_str(),
                 t.diagnosis.empty() ? "" : ": ",
                 t.diagnosis.c_str());
  }
  return 1;
}

// The job's held-out datasets, when it names any.
std::optional<calib::ValidationResult> ValidateHeldOut(const calib::CalibrationProblem& job,
                                                       calib::Reporter& reporter) {
  if (!job.validation.enabled()) return std::nullopt;
  calib::ValidationResult validation = calib::Validate(job, job.validation, reporter);
  for (const calib::HeldOutStats& h : validation.datasets) {
    reporter.Progress("  held out '" + h.dataset + "': " + std::to_string(h.samples) + " samples, rms " +
                      calib::Length(h.rms_m) + " (covariance predicts " + calib::Length(h.predicted_rms_m) + ")");
  }
  return validation;
}

// The files of the run folder that exist, as "{a,b,...}" lists them.
std::string WrittenFiles(const std::filesystem::path& out) {
  std::string files;
  for (const char* f : {"result.json",
                        "robot.json",
                        "nominal_robot.json",
                        "robot.urdf",
                        "joint_table.csv",
                        "dh_table.csv",
                        "robot_dh.json",
                        "identifiability.json",
                        "residuals.csv",
                        "report.md",
                        "report.html"}) {
    if (std::filesystem::exists(out / f)) files += (files.empty() ? "" : ",") + std::string(f);
  }
  return files;
}

// The final lines: the result (before -> after, what the data identify) and what was written.
void PrintRunSummary(const calib::CalibrationProblem& job,
                     const calib::AnalyzedRun& analyzed,
                     const std::filesystem::path& out) {
  const calib::RunResult& result = analyzed.run;
  const calib::TrialResult& best = result.trials[result.best];
  std::string line = job.name + ": mean error " + calib::Length(best.before.all.mean_m) + " -> " +
                     calib::Length(best.after.all.mean_m) + " over " + std::to_string(best.after.all.count) +
                     " samples";
  if (best.after.has_held_out) {
    line += "; held-out vs truth " + calib::Length(best.before.held_out.mean_m) + " -> " +
            calib::Length(best.after.held_out.mean_m);
  }
  const size_t starts = result.trials.size();
  line += " (" + (starts == 1 ? std::string("1 start") : "best of " + std::to_string(starts) + " starts") + ", " +
          std::to_string(best.iterations) + " iterations, " + calib::SignificantDigits(best.time_s) + " s)";
  const calib::Identifiability& id = analyzed.at_solution.identifiability;
  const std::string fixed = analyzed.auto_fixed.empty()
                                ? std::string()
                                : ", " + std::to_string(analyzed.auto_fixed.size()) + " dependent values fixed";
  std::printf("%s\nidentifiability: rank %d of %zu free parameters%s\nwrote %s/{%s}\n",
              line.c_str(),
              id.rank,
              id.columns.size(),
              fixed.c_str(),
              out.c_str(),
              WrittenFiles(out).c_str());
}

// An implausible result is reported; exit 1 unless the job accepts it.
int PlausibilityExit(const calib::PlausibilityCheck& plausibility, calib::Reporter& reporter) {
  if (plausibility.ok()) return 0;
  std::string text = plausibility.accepted ? "implausible result, accepted by the job (accept_implausible):"
                                           : "error: implausible result (robot.urdf not written; the job's "
                                             "\"accept_implausible\": true accepts it):";
  for (const std::string& r : plausibility.reasons) text += "\n  - " + r;
  if (plausibility.accepted) {
    reporter.Warning(text);
  } else {
    PrintError(text);
  }
  return plausibility.accepted ? 0 : 1;
}

int RunJob(const std::vector<std::string>& args) {
  StderrReporter reporter;
  const calib::CalibrationProblem job = calib::LoadJob(args[0], reporter);
  const std::vector<AfterFit> after_fit = PrepareRunExtensions(job);
  reporter.Progress("job '" + job.name + "': robot " + job.model->name + ", " +
                    std::to_string(job.parameters.NumFree()) + " free parameters, " +
                    std::to_string(job.perturbation.trials) + " start(s)");
  calib::OutputFolder out(FLAGS_out, "run");  // refused now (inputs read), not after the solve
  const calib::AnalyzedRun analyzed = calib::RunAndAnalyze(job, reporter);
  const calib::RunResult& result = analyzed.run;
  if (result.best < 0) return ReportNoConvergence(args[0], result);
  RunAdditions additions;
  for (const AfterFit& step : after_fit) step(job, result.trials[result.best].final, reporter, &additions);
  const std::optional<calib::ValidationResult> validation = ValidateHeldOut(job, reporter);
  calib::RunOutputNotes notes;
  out.Write([&](const std::filesystem::path& dir) {
    notes = calib::WriteRunOutputs(
        job, analyzed, dir, additions.extra, additions.files, FLAGS_plots, validation ? &*validation : nullptr);
  });
  PrintNotes(out.notes());
  for (const std::string& w : notes.warnings) reporter.Warning("warning: " + w);
  for (const std::string& line : notes.frames) PrintDetail(line);
  PrintRunSummary(job, analyzed, out.path());
  return PlausibilityExit(notes.plausibility, reporter);
}

const bool kRunRegistered =
    RegisterCommand("run",
                    {kRunUsage,
                     "Run a calibration job: load the robot and datasets, check identifiability (a loud "
                     "warning when rank-deficient; \"identifiability\": {\"auto_fix\": true} fixes the "
                     "dependent values), solve from every start, analyse the solution, check it on the job's "
                     "held-out data, and write the run folder: DIR/result.json, robot.json, nominal_robot.json, "
                     "joint_table.csv, identifiability.json, residuals.csv, report.md and report.html (plots/ "
                     "with --plots), and, where the robot allows, robot.urdf, dh_table.csv and robot_dh.json. "
                     "Prints the accuracy of every frame, then the result: the mean error before -> after (and "
                     "against the truth on held-out data when simulated), the rank, and what was written. Exits "
                     "2 on bad input and 1 when no start converges, writing nothing; 1 on an implausible result "
                     "(written, without robot.urdf) unless the job accepts it.",
                     {"out", "quiet", "plots"},
                     RunJob,
                     Arguments{1, 1, "job file (JOB.json)", {kOutFolder}}});

}  // namespace
}  // namespace calib::cli
