// Is the reported covariance honest? Validation that can fail: whole datasets
// drawn again from the simulator that made a job's dataset (a new truth, new
// configurations, the sensors' own errors: skin activation, encoders,
// compliance), each calibrated by the job as a user would run it (from the
// nominal values), and every estimate compared with its truth-equivalent by
// the std the run reports.
//
// It answers "would the error bars of this job be right on the next dataset
// of this kind?", which the Monte Carlo study against the Cramér–Rao bound
// (monte_carlo.h) cannot: that one redraws the model's own Gaussian noise on
// fixed poses around a fixed truth, so it checks the estimator and the
// covariance formula given the noise model, never the noise model itself.
#pragma once

#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "models/base/reporter.h"

namespace calib {

struct SimulatorDrawOptions {
  int draws = 20;
  uint64_t first_seed = 1;  // draw k simulates with seed first_seed + k
  int threads = 1;          // draws made concurrently (the result does not depend on it)
  bool IsValid(std::string* error) const;
};

// One job's figures over the draws.
struct JobHonesty {
  std::string job;                    // the job file
  int runs = 0;                       // draws calibrated with a truth check
  std::vector<std::string> failures;  // "seed S: what went wrong"
  int values = 0;                     // z values pooled (base values x runs)
  double pooled_rms_z = 0;            // sqrt(sum z^2 / values): 1 when honest
  int beyond_3_sigma = 0;
  double gaussian_beyond_3_sigma = 0;  // 0.27 % of values
  // e^T C^-1 e over each run's identifiable set (C unscaled by the variance
  // factor), averaged; its dimension when honest, within the 95 % band of
  // the mean of `runs` chi-square draws.
  double mean_nees = 0;
  double nees_dof = 0;
  double nees_band_lo = 0, nees_band_hi = 0;
  struct Value {
    std::string name;
    int count = 0;
    double mean_z = 0;  // beyond +-1: biased the same way run after run
    double rms_z = 0;
  };
  std::vector<Value> per_value;  // in the first run's order
};

struct SimulatorDrawResult {
  std::filesystem::path dataset;  // the simulated dataset drawn again
  std::string scenario;
  std::vector<uint64_t> seeds;
  std::vector<JobHonesty> jobs;
};

// Every job must calibrate one and the same simulated dataset (its file
// records how it was simulated: calib simulate writes the recipe). Each
// draw is written into a temporary folder of its own, removed after use.
// Throws InputError for jobs that do not qualify.
SimulatorDrawResult RunSimulatorDraws(const std::vector<std::filesystem::path>& jobs,
                                      const SimulatorDrawOptions& options,
                                      Reporter& reporter);

// A Markdown table: per job the pooled rms z, the count beyond 3 sigma with
// the Gaussian expectation, the mean NEES with its band, the values biased
// beyond 1 sigma on average.
std::string SimulatorDrawTable(const SimulatorDrawResult& result);

}  // namespace calib
