// `calib bench JOB.json --out DIR`: the job's solve timed under a matrix of
// solver settings (calib/analysis/settings_bench.h). The matrix comes from
// the job's "bench" block, which this file makes a block job files may hold.
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include "calib/analysis/settings_bench.h"
#include "calib/cli/cli_flags.h"
#include "calib/cli/cli_util.h"
#include "calib/cli/command.h"
#include "calib/engine/bench_settings.h"
#include "calib/engine/job.h"
#include "calib/engine/job_blocks.h"
#include "calib/engine/solver_options.h"
#include "calib/report/bench_report.h"
#include "datasets/io/json_reader.h"
#include "datasets/io/output_folder.h"

DEFINE_string(settings, "", "bench: a JSON file of settings to time (replaces the job's \"bench\" block).");
DEFINE_int32(repeats, 0, "bench: timed solves per setting (0: the bench block's, default 5).");

namespace calib::cli {
namespace {

constexpr const char* kBenchUsage =
    "calib bench JOB.json --out DIR [--settings FILE.json] [--repeats N] [--noplots] [--quiet]";

// The reference and the fastest setting that agrees with it; exit 1 when none does.
int PrintBench(const calib::CalibrationProblem& job,
               const calib::BenchReport& bench,
               const std::filesystem::path& out) {
  const calib::BenchResult& ref = bench.results[0];
  std::printf("%s: reference (%s, %s) median %.3f ms, %d iterations, %s\n",
              job.name.c_str(),
              calib::LinearSolverNames().Name(ref.setting.linear_solver),
              calib::TrustRegionNames().Name(ref.setting.trust_region),
              ref.median_s * 1e3,
              ref.iterations,
              ref.termination.c_str());
  if (bench.fastest_agreeing >= 0) {
    const calib::BenchResult& f = bench.results[bench.fastest_agreeing];
    std::printf("fastest agreeing setting: %s, median %.3f ms (%.2fx the reference)\n",
                f.setting.name.c_str(),
                f.median_s * 1e3,
                ref.median_s / f.median_s);
  } else {
    std::printf("no setting agrees with the reference (it did not converge: %s)\n", ref.message.c_str());
  }
  std::printf("wrote %s/{bench.json,bench.md,bench.html}\n", out.c_str());
  return bench.fastest_agreeing >= 0 ? 0 : 1;
}

int Bench(const std::vector<std::string>& args) {
  RequireRange("repeats", FLAGS_repeats, 0, 1000, "");
  StderrReporter reporter;
  const calib::CalibrationProblem job = calib::LoadJob(args[0], reporter);
  calib::BenchOptions options =
      FLAGS_settings.empty() ? calib::ReadBenchOptions(job, calib::JobBlock(job, "bench"), args[0], "bench")
                             : calib::ReadBenchOptions(job, calib::ReadJsonFile(FLAGS_settings), FLAGS_settings, "");
  if (FLAGS_repeats > 0) options.repeats = FLAGS_repeats;
  reporter.Progress("job '" + job.name + "': " + std::to_string(options.settings.size()) + " settings, " +
                    std::to_string(options.warmup) + " warm-up and " + std::to_string(options.repeats) +
                    " timed solves each");
  calib::OutputFolder out(FLAGS_out, "bench");
  const calib::BenchReport bench = calib::RunSettingsBench(job, options, reporter);
  out.Write([&](const std::filesystem::path& dir) { calib::WriteBenchOutputs(bench, dir, FLAGS_plots); });
  PrintNotes(out.notes());
  return PrintBench(job, bench, out.path());
}

// The "bench" block is registered with the command, before main runs: a job
// that holds one loads under every command (calib analyze, calib run).
bool Register() {
  calib::RegisterBenchJobBlock();
  return RegisterCommand(
      "bench",
      {kBenchUsage,
       "Time the job's solve under a matrix of solver settings: linear solver and its dense or sparse "
       "backend, trust region (Levenberg-Marquardt, dogleg traditional and subspace), Jacobi scaling, "
       "threads, loss, and derivatives (the engine's chain rule, autodiff of the whole chain, numeric "
       "central differences). Each setting: warm-up, then repeats; median and min-max time, iterations, "
       "final cost and whether it agrees with the reference (the job's own settings). The matrix comes "
       "from the job's \"bench\" block or --settings (docs/formats.md). Writes DIR/bench.json, bench.md, "
       "bench.html and plots/bench.svg, and names the fastest setting that agrees.",
       {"out", "quiet", "plots", "settings", "repeats"},
       Bench,
       Arguments{1, 1, "job file (JOB.json)", {kOutFolder}}});
}

const bool kBenchRegistered = Register();

}  // namespace
}  // namespace calib::cli
