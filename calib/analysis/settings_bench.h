// `calib bench`: one calibration problem solved under a matrix of solver
// settings — linear solver with its dense or sparse backend, trust region
// (Levenberg-Marquardt, traditional or subspace dogleg), Jacobi scaling,
// threads, loss, and how residuals are differentiated (the engine's chain
// rule, autodiff of the whole chain, central numeric differences) — each
// warmed up, then timed over repeats, and compared with the reference (the
// job's own settings).
#pragma once

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "calib/engine/bench_settings.h"
#include "calib/engine/calibration_problem.h"
#include "calib/engine/solve.h"
#include "models/base/reporter.h"

namespace calib {

// The summary (SolveSummary) is the median solve's.
struct BenchResult : SolveSummary {
  BenchSetting setting;
  std::vector<double> times_s;  // Ceres' total time of each timed solve
  double median_s = 0, min_s = 0, max_s = 0;
  bool comparable = true;               // false when the setting changes the cost function (a loss)
  double cost_relative_difference = 0;  // |cost - cost_ref| / cost_ref
  double parameter_max_difference = 0;  // max |x - x_ref| over the free coordinates (m, rad)
  // max |x - x_ref| / sigma over the identifiable free coordinates, sigma their
  // standard deviation at the reference's solution (-1 when unknown: no
  // covariance there).
  double parameter_max_difference_sigma = -1;
  bool agrees = false;                  // converged, comparable, cost within the tolerance
  std::string error;                    // why the setting could not run (Ceres refused it)
};

struct BenchReport {
  std::string job;
  int num_residuals = 0, num_parameters = 0;
  int repeats = 0, warmup = 0;
  double cost_tolerance = 0;
  std::vector<std::string> auto_fixed;  // dependent values held (identifiability.auto_fix)
  std::vector<BenchResult> results;     // results[0]: the reference
  int fastest_agreeing = -1;            // index into results
};

// Solves the problem's first start under every setting; progress through
// `reporter`. Interrupted by a stop signal between solves.
BenchReport RunSettingsBench(const CalibrationProblem& problem, const BenchOptions& options, Reporter& reporter);

nlohmann::json ToJson(const BenchReport& report);

}  // namespace calib
