// `calib montecarlo JOB.json... --out DIR`: is the covariance the jobs report
// honest? Whole datasets drawn again from the simulator that made them
// (calib/analysis/simulator_draws.h), or the model's own noise on fixed poses
// (calib/analysis/monte_carlo.h).
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include "calib/analysis/monte_carlo.h"
#include "calib/analysis/simulator_draws.h"
#include "calib/cli/cli_flags.h"
#include "calib/cli/cli_util.h"
#include "calib/cli/command.h"
#include "calib/engine/job.h"
#include "calib/report/montecarlo_report.h"
#include "datasets/io/output_folder.h"
#include "models/base/errors.h"

DEFINE_string(draw,
              "simulator",
              "montecarlo: simulator (whole datasets drawn again from the dataset's simulator: is the noise model "
              "right?) or model (the model's own noise on fixed poses: the Cramér-Rao check).");
DEFINE_int32(draws, 20, "montecarlo: simulated datasets (or noise draws) K.");
DEFINE_int32(threads, 2, "montecarlo: draws made concurrently (the result does not depend on it).");

namespace calib::cli {
namespace {

constexpr const char* kMontecarloUsage =
    "calib montecarlo JOB.json [JOB.json...] --out DIR [--draw simulator|model] [--draws K] [--seed S] "
    "[--threads N] [--quiet]";

void WriteStudy(calib::OutputFolder& out, const nlohmann::json& result, const std::string& table) {
  out.Write([&](const std::filesystem::path& dir) { calib::WriteMonteCarloOutputs(dir, result, table); });
  PrintNotes(out.notes());
  std::printf("%swrote %s/{montecarlo.json,montecarlo.md}\n", table.c_str(), out.path().c_str());
}

// --draw model: one job, the model's own noise on its fixed poses (the Cramér-Rao check).
int ModelDraws(const std::vector<std::string>& args, calib::Reporter& reporter) {
  if (args.size() != 1)
    return UsageError("--draw model validates one job, got " + std::to_string(args.size()), kMontecarloUsage);
  const calib::CalibrationProblem job = calib::LoadJob(args[0], reporter);
  calib::OutputFolder out(FLAGS_out, "montecarlo");
  calib::MonteCarloOptions o;
  o.draws = FLAGS_draws;
  o.seed = FLAGS_seed;
  o.threads = FLAGS_threads;
  // The study perturbs every dataset's angles alike: by the noise they all carry.
  o.encoder_sigma_rad = job.datasets.at(0).encoder_sigma_rad;
  for (const calib::Dataset& d : job.datasets) {
    if (d.encoder_sigma_rad != o.encoder_sigma_rad) {
      throw calib::InputError(args[0] +
                              ": --draw model perturbs every dataset's angles by one encoder noise; "
                              "the datasets '" +
                              job.datasets[0].spec.name + "' and '" + d.spec.name +
                              "' carry different ones (build/bin/cramer_rao --encoder_sigma_deg chooses one)");
    }
  }
  const calib::MonteCarloResult r = calib::RunMonteCarlo(job, o, reporter);
  WriteStudy(out, calib::ToJson(r), calib::MonteCarloTable(r));
  return 0;
}

// --draw simulator: whole datasets drawn again from each job's simulation recipe.
int SimulatorDraws(const std::vector<std::string>& args, calib::Reporter& reporter) {
  std::vector<std::filesystem::path> jobs(args.begin(), args.end());
  calib::OutputFolder out(FLAGS_out, "montecarlo");
  calib::SimulatorDrawOptions o;
  o.draws = FLAGS_draws;
  o.first_seed = FLAGS_seed;
  o.threads = FLAGS_threads;
  reporter.Progress(std::to_string(o.draws) + " datasets drawn again from the simulator, seeds " +
                    std::to_string(o.first_seed) + "-" + std::to_string(o.first_seed + o.draws - 1));
  const calib::SimulatorDrawResult r = calib::RunSimulatorDraws(jobs, o, reporter);
  const std::string table = calib::SimulatorDrawTable(r);
  for (const calib::JobHonesty& h : r.jobs) {
    if (h.runs < 2) {
      std::fprintf(stderr,
                   "%s\nerror: %s: %d of %d draws gave a truth check (see above); nothing written\n",
                   table.c_str(),
                   h.job.c_str(),
                   h.runs,
                   o.draws);
      return 1;
    }
  }
  WriteStudy(out, calib::ToJson(r), table);
  return 0;
}

int MonteCarloCommand(const std::vector<std::string>& args) {
  if (FLAGS_draw != "simulator" && FLAGS_draw != "model") {
    return UsageError("--draw: expected simulator or model, got '" + FLAGS_draw + "'", kMontecarloUsage);
  }
  RequireRange("draws", FLAGS_draws, 2, 100000, "");
  RequireRange("threads", FLAGS_threads, 1, 256, "");
  StderrReporter reporter;
  return FLAGS_draw == "model" ? ModelDraws(args, reporter) : SimulatorDraws(args, reporter);
}

const bool kMontecarloRegistered = RegisterCommand(
    "montecarlo",
    {kMontecarloUsage,
     "Is the covariance the jobs report honest? --draw simulator (default): whole datasets drawn again from "
     "the simulator that made the jobs' one dataset (seeds S .. S+K-1: a new truth, poses, the sensors' own "
     "errors; the dataset.json records its simulation recipe), each calibrated as the job says; per job the "
     "pooled rms z of every estimate against its truth-equivalent, the count beyond 3 sigma, the mean NEES "
     "with its band and the values biased across draws. It checks the noise model itself. --draw model: "
     "one job, the model's own noise on its fixed poses around the truth (the Cramer-Rao check: the "
     "estimator and the covariance formula given the noise model; it cannot see a wrong noise model). "
     "Writes DIR/montecarlo.json and montecarlo.md.",
     {"out", "quiet", "draw", "draws", "seed", "threads"},
     MonteCarloCommand,
     Arguments{1, 100000, "job files (JOB.json...)", {kOutFolder}},
     {{"seed",
       "The first seed S: --draw simulator draws its datasets with seeds S .. S+K-1; --draw model its noise "
       "draws from S (each draw a stream of its own)."}}});

}  // namespace
}  // namespace calib::cli
