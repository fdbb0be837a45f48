// `calib bench`: one calibration problem solved under a matrix of solver
// settings — linear solver with its dense or sparse backend, trust region
// (Levenberg-Marquardt, traditional or subspace dogleg), Jacobi scaling,
// threads, loss, and how residuals are differentiated (the engine's chain
// rule, autodiff of the whole chain, central numeric differences) — each
// warmed up, then timed over repeats, and compared with the reference (the
// job's own settings).
#pragma once

#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "calib/engine/calibration_problem.h"
#include "models/base/reporter.h"

namespace calib {

struct BenchSetting {
  std::string name;                   // what differs from the reference ("reference" for it)
  std::string linear_solver;          // as SolverOptions::linear_solver
  std::string backend;                // eigen | lapack (dense), suite_sparse | eigen_sparse (sparse), "" (cgnr)
  std::string trust_region;           // levenberg_marquardt | dogleg_traditional | dogleg_subspace
  bool jacobi_scaling = true;
  int threads = 1;
  std::optional<LossOptions> loss;    // every dataset's loss; none: each dataset's own
  std::string derivatives;            // chain_rule | chain_autodiff | numeric
};

// The reference setting: the problem's own solver options, chain-rule
// derivatives, each dataset's own loss.
BenchSetting ReferenceSetting(const CalibrationProblem& problem);

struct BenchOptions {
  int repeats = 5;
  int warmup = 1;
  double cost_tolerance = 1e-9;        // relative difference of the final cost to the reference's
  std::vector<BenchSetting> settings;  // settings[0] is the reference
};

// The settings to time, from a "bench" block (null: the defaults): the job's
// own, or a settings file given on the command line, which replaces it;
// `file` and `path` ("bench" in a job, "" for a file of its own) name it in
// errors. "combine": "one_at_a_time" (the
// default) varies each listed dimension alone around the reference;
// "product" takes every combination of the listed values (dimensions not
// listed stay at the reference). Throws InputError naming the file and key.
BenchOptions ReadBenchOptions(const CalibrationProblem& problem,
                              const nlohmann::json& block,
                              const std::string& file,
                              const std::string& path);

struct BenchResult {
  BenchSetting setting;
  std::vector<double> times_s;  // Ceres' total time of each timed solve
  double median_s = 0, min_s = 0, max_s = 0;
  // Of the median solve: preprocessing (Ceres' checks and the reduced
  // program), evaluating residuals alone, residuals and J, solving the linear
  // systems.
  double preprocessor_s = 0, residual_s = 0, jacobian_s = 0, linear_solver_s = 0;
  int iterations = 0;
  int jacobian_evaluations = 0;
  double initial_cost = 0, final_cost = 0;
  std::string termination;  // Ceres' termination type
  std::string message;      // Ceres' message
  bool converged = false;
  bool comparable = true;               // false when the setting changes the cost function (a loss)
  double cost_relative_difference = 0;  // |cost - cost_ref| / cost_ref
  double parameter_max_difference = 0;  // max |x - x_ref| over the free coordinates (m, rad)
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

nlohmann::json ToJson(const BenchSetting& setting);
nlohmann::json ToJson(const BenchReport& report);

}  // namespace calib
