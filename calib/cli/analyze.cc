// `calib analyze JOB.json --out DIR`: what the job's data can identify, at its
// initial values, before any fit.
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include "calib/analysis/analysis.h"
#include "calib/cli/cli_flags.h"
#include "calib/cli/cli_util.h"
#include "calib/cli/command.h"
#include "calib/engine/job.h"
#include "calib/report/output.h"
#include "datasets/io/output_folder.h"

namespace calib::cli {
namespace {

constexpr const char* kAnalyzeUsage = "calib analyze JOB.json --out DIR [--noplots] [--quiet]";

int Analyze(const std::vector<std::string>& args) {
  StderrReporter reporter;
  const calib::CalibrationProblem job = calib::LoadJob(args[0], reporter);
  calib::OutputFolder out(FLAGS_out, "analyze");
  const calib::Analysis analysis = calib::AnalyzeAt(job, job.initial, job.parameters);
  out.Write([&](const std::filesystem::path& dir) { calib::WriteAnalysisOutputs(job, analysis, dir, FLAGS_plots); });
  PrintNotes(out.notes());
  const calib::Identifiability& id = analysis.identifiability;
  if (id.num_residuals < static_cast<int>(id.columns.size())) {
    std::printf("%s: only %d residuals for %zu free parameters: at most %d combinations can be identified\n",
                job.name.c_str(),
                id.num_residuals,
                id.columns.size(),
                id.num_residuals);
  }
  std::printf(
      "%s: %zu free parameters, rank %d; %zu not identifiable, %zu weakly identifiable; O1 %.4g (identifiable set)\n",
      job.name.c_str(),
      id.columns.size(),
      id.rank,
      id.unidentifiable.size(),
      id.weakly_identifiable.size(),
      id.observability_base.O1);
  for (const auto& c : id.unidentifiable) PrintDetail("  - " + c.words);
  std::printf("wrote %s/{identifiability.json,report.md,report.html}\n", out.path().c_str());
  return 0;
}

const bool kAnalyzeRegistered =
    RegisterCommand("analyze",
                    {kAnalyzeUsage,
                     "Observability and identifiability of the job's free parameters at its initial values, "
                     "before any fit: singular values, rank, indices O1-O5, the combinations the data cannot "
                     "see, a base parameter set and the covariance of the identifiable part. Writes "
                     "DIR/identifiability.json, report.md and report.html (plots/ with --plots); prints the rank "
                     "and the combinations the data cannot see.",
                     {"out", "quiet", "plots"},
                     Analyze,
                     Arguments{1, 1, "job file (JOB.json)", {kOutFolder}}});

}  // namespace
}  // namespace calib::cli
