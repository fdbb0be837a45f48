// Monte Carlo validation of a job's covariance, two ways (--draw):
//  model      (default) against the Cramér-Rao bound: fixed poses, the true
//             parameters, K draws of the model's own noise; per identifiable
//             parameter the sample std over the predicted std, bias in sigma,
//             coverage, and the NEES with its chi^2 band. Checks the
//             estimator and the covariance formula given the noise model.
//             Default: the seed-1 problem (examples/seed1/exp1.json) with the
//             dependent value fixed, 200 draws of Gaussian position noise.
//  simulator  whole datasets drawn again from the simulator that made the
//             job's dataset (seeds S .. S+K-1: truth, poses, the sensors' own
//             errors), each calibrated as the job says; pooled rms z, count
//             beyond 3 sigma, mean NEES, values biased across draws. Checks
//             the noise model too (calib/analysis/simulator_draws.h). Several
//             --job files (comma-separated) share the draws.
//   build/bin/cramer_rao [--job FILE[,FILE...]] [--draw model|simulator] [--draws K] [--seed S] [--threads N]
//                        [--encoder_sigma_deg X]
#include <gflags/gflags.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <sstream>
#include <string>
#include <vector>

#include "bench/program.h"
#include "calib/analysis/monte_carlo.h"
#include "calib/analysis/simulator_draws.h"
#include "calib/engine/job.h"
#include "models/base/errors.h"

DEFINE_string(job, "examples/seed1/exp1.json",
              "Job whose first dataset (with a truth) fixes poses and noise; with --draw simulator, several "
              "comma-separated jobs of the same simulated dataset.");
DEFINE_string(draw, "model",
              "model: the model's own noise on fixed poses (the Cramér-Rao check); simulator: whole datasets from "
              "the dataset's simulator.");
DEFINE_int32(draws, 200, "Number of draws K (noise draws, or simulated datasets).");
DEFINE_uint64(seed, 1, "Seed of the noise draws; with --draw simulator the first simulation seed.");
DEFINE_int32(threads, 2, "Draws solved concurrently (the result does not depend on it).");
DEFINE_double(encoder_sigma_deg, 0.0, "Also perturb recorded joint angles (errors in variables) [deg].");

// Progress and warnings on stderr, the table on stdout.
struct StderrReporter : calib::Reporter {
  void Progress(const std::string& line) override { std::fprintf(stderr, "%s\n", line.c_str()); }
  void Warning(const std::string& text) override { std::fprintf(stderr, "%s\n", text.c_str()); }
};

int main(int argc, char** argv) {
  calib::bench::StartProgram(&argc, &argv, "Monte Carlo validation of the covariance against the Cramér-Rao bound");
  StderrReporter reporter;
  try {
    if (FLAGS_draw != "model" && FLAGS_draw != "simulator") {
      throw calib::InputError("--draw: expected model or simulator, got '" + FLAGS_draw + "'");
    }
    if (FLAGS_draw == "simulator") {
      if (FLAGS_encoder_sigma_deg != 0) {
        throw calib::InputError("--encoder_sigma_deg: the simulator draws its own encoder noise");
      }
      std::vector<std::filesystem::path> jobs;
      std::stringstream list(FLAGS_job);
      for (std::string item; std::getline(list, item, ',');) jobs.emplace_back(item);
      calib::SimulatorDrawOptions o;
      o.draws = FLAGS_draws;
      o.first_seed = FLAGS_seed;
      o.threads = FLAGS_threads;
      std::fprintf(stderr, "%s: %d simulated datasets\n", FLAGS_job.c_str(), o.draws);
      const auto start = std::chrono::steady_clock::now();
      const calib::SimulatorDrawResult r = calib::RunSimulatorDraws(jobs, o, reporter);
      const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      std::fprintf(stderr, "%d draws in %.1f s on %d thread(s)\n", o.draws, seconds, o.threads);
      std::printf("%s", calib::SimulatorDrawTable(r).c_str());
      for (const calib::JobHonesty& h : r.jobs) {
        if (h.runs < 2) {
          std::fprintf(stderr, "error: %s: %d of %d draws gave a truth check\n", h.job.c_str(), h.runs, o.draws);
          return 1;
        }
      }
      return 0;
    }
    const calib::CalibrationProblem job = calib::LoadJob(FLAGS_job, calib::SilentReporter());
    calib::MonteCarloOptions o;
    o.draws = FLAGS_draws;
    o.seed = FLAGS_seed;
    o.encoder_sigma_rad = FLAGS_encoder_sigma_deg * M_PI / 180;
    o.threads = FLAGS_threads;
    std::fprintf(
        stderr, "%s: %d draws%s\n", FLAGS_job.c_str(), o.draws, o.encoder_sigma_rad > 0 ? " with encoder noise" : "");
    const auto start = std::chrono::steady_clock::now();
    const calib::MonteCarloResult r = calib::RunMonteCarlo(job, o, reporter);
    const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    std::fprintf(stderr, "%d draws in %.2f s on %d thread(s)\n", o.draws, seconds, o.threads);
    std::printf("%s", calib::MonteCarloTable(r).c_str());
  } catch (const calib::InputError& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 1;
  }
  return 0;
}
