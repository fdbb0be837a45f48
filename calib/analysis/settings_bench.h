// `calib bench`: one calibration problem solved under a matrix of solver
// settings — linear solver (and sparse backend), trust region and dogleg
// type, Jacobi scaling, threads, loss, and how residuals are differentiated
// (the engine's chain rule, autodiff of the whole chain, central numeric
// differences) — each warmed up, then timed over repeats, and compared with
// the reference setting's solution.
#pragma once

#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "calib/engine/calibration_problem.h"
#include "models/base/reporter.h"

namespace calib {

struct BenchSetting {
  std::string name;                        // what differs from the reference, for people
  SolverOptions solver;                    // linear solver, trust region, threads, loss
  std::string dogleg = "traditional";      // traditional | subspace (with dogleg)
  bool jacobi_scaling = true;
  std::string sparse_backend = "suite_sparse";  // suite_sparse | eigen_sparse (sparse solvers)
  std::string derivatives = "chain_rule";  // chain_rule | chain_autodiff | numeric
  nlohmann::json ToJson() const;
};

struct BenchOptions {
  int repeats = 5;
  int warmup = 1;
  double cost_tolerance = 1e-9;        // relative difference of the final cost to the reference's
  std::vector<BenchSetting> settings;  // the first is the reference
  bool IsValid(std::string* error) const;
};

// The problem's own solver options first, then each dimension varied on its
// own ("one_at_a_time"), or every combination of the listed values
// ("product"), from the job's "bench" block (may be null: the defaults) and
// a file given on the command line (may be null), which overrides it.
// Throws InputError naming the file and field.
BenchOptions ReadBenchOptions(const CalibrationProblem& problem, const nlohmann::json& json, const std::string& file);

struct BenchResult {
  BenchSetting setting;
  std::vector<double> times_s;  // Ceres' total time of each timed solve
  double median_s = 0, min_s = 0, max_s = 0;
  int iterations = 0;
  double final_cost = 0;
  std::string termination;
  bool converged = false;
  bool comparable = true;            // false when the setting changes the cost function (a loss)
  double cost_relative_difference = 0;  // to the reference's final cost
  double parameter_max_difference = 0;  // max |x - x_ref| over the free values (m, rad)
  bool agrees = false;               // converged, comparable, cost within the tolerance
  std::string error;                 // why the setting could not run (e.g. Ceres refused it)
};

struct BenchReport {
  std::string job;
  int num_residuals = 0, num_parameters = 0;
  int repeats = 0;
  double cost_tolerance = 0;
  std::vector<BenchResult> results;  // results[0]: the reference
  int fastest_agreeing = -1;
};

BenchReport RunSettingsBench(const CalibrationProblem& problem, const BenchOptions& options, Reporter& reporter);
nlohmann::json ToJson(const BenchReport& report);

}  // namespace calib
