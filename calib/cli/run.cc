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

namespace calib::cli {
namespace {

constexpr const char* kUsage = "calib run JOB.json --out DIR [--quiet]";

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
    char line[200];
    std::snprintf(line,
                  sizeof line,
                  "  held out '%s': %d samples, rms %.3f mm (covariance predicts %.3f mm)",
                  h.dataset.c_str(),
                  h.samples,
                  1e3 * h.rms_m,
                  1e3 * h.predicted_rms_m);
    reporter.Progress(line);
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

void PrintRunSummary(const calib::CalibrationProblem& job,
                     const calib::AnalyzedRun& analyzed,
                     const std::filesystem::path& out) {
  const calib::RunResult& result = analyzed.run;
  const calib::TrialResult& best = result.trials[result.best];
  std::printf("%s: mean error %.5f m -> %.5f m over %d samples",
              job.name.c_str(),
              best.before.all.mean_m,
              best.after.all.mean_m,
              best.after.all.count);
  if (best.after.has_held_out) {
    std::printf("; held-out vs truth %.5f m -> %.5f m", best.before.held_out.mean_m, best.after.held_out.mean_m);
  }
  const calib::Identifiability& id = analyzed.at_solution.identifiability;
  const std::string fixed = analyzed.auto_fixed.empty()
                                ? std::string()
                                : ", " + std::to_string(analyzed.auto_fixed.size()) + " dependent values fixed";
  std::printf(
      " (best of %zu starts, %d iterations, %.3f s)\nidentifiability: rank %d of %zu free parameters%s\n"
      "wrote %s/{%s}\n",
      result.trials.size(),
      best.iterations,
      best.time_s,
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
  reporter.Warning(text);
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
  for (const std::string& line : notes.frames) std::printf("%s\n", line.c_str());
  PrintRunSummary(job, analyzed, out.path());
  return PlausibilityExit(notes.plausibility, reporter);
}

const bool kRegistered =
    RegisterCommand("run",
                    {kUsage,
                     "Run a calibration job: load the robot and datasets, check identifiability (a loud "
                     "warning when rank-deficient; \"identifiability\": {\"auto_fix\": true} fixes the "
                     "dependent values), solve from every start, analyse the solution, write "
                     "DIR/result.json, DIR/robot.json, DIR/identifiability.json and DIR/report.md. Exits "
                     "non-zero, writing nothing, on bad input or when no start converges.",
                     {"out", "quiet", "plots"},
                     RunJob,
                     Arguments{1, 1, "job file", {"--out"}}});

}  // namespace
}  // namespace calib::cli
