// Monte Carlo study against the Cramér-Rao bound on a simulated problem: fixed
// poses, true parameters, K noise draws, per identifiable parameter the sample
// std over the predicted std, bias in sigma, coverage, and the NEES with its
// chi^2 band. Default: the seed-1 problem (examples/seed1/exp1.json) with the
// dependent value fixed, 200 draws of Gaussian position noise.
//   build/bin/cramer_rao [--job FILE] [--draws K] [--seed S] [--threads N] [--encoder_sigma_deg X]
#include <gflags/gflags.h>

#include <chrono>
#include <cstdio>

#include "calib/analysis/monte_carlo.h"
#include "calib/engine/job.h"
#include "models/base/errors.h"

DEFINE_string(job, "examples/seed1/exp1.json", "Job whose first dataset (with a truth) fixes poses and noise.");
DEFINE_int32(draws, 200, "Number of noise draws K.");
DEFINE_uint64(seed, 1, "Seed of the noise draws.");
DEFINE_int32(threads, 2, "Draws solved concurrently (the result does not depend on it).");
DEFINE_double(encoder_sigma_deg, 0.0, "Also perturb recorded joint angles (errors in variables) [deg].");

int main(int argc, char** argv) {
  gflags::SetUsageMessage("Monte Carlo validation of the covariance against the Cramér-Rao bound");
  gflags::ParseCommandLineFlags(&argc, &argv, true);
  try {
    const calib::CalibrationProblem job = calib::LoadJob(FLAGS_job, calib::SilentReporter());
    calib::MonteCarloOptions o;
    o.draws = FLAGS_draws;
    o.seed = FLAGS_seed;
    o.encoder_sigma_rad = FLAGS_encoder_sigma_deg * M_PI / 180;
    o.threads = FLAGS_threads;
    std::fprintf(
        stderr, "%s: %d draws%s\n", FLAGS_job.c_str(), o.draws, o.encoder_sigma_rad > 0 ? " with encoder noise" : "");
    struct : calib::Reporter {
      void Progress(const std::string& line) override { std::fprintf(stderr, "%s\n", line.c_str()); }
      void Warning(const std::string& text) override { std::fprintf(stderr, "%s\n", text.c_str()); }
    } reporter;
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
