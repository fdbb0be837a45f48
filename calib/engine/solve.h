// Problem -> Solve -> Result: builds one ceres::Problem from a job's datasets,
// solves it from one or more starts, and evaluates every start before and
// after against the data and, for simulated data, against the true robot.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include <ceres/solver.h>

#include "calib/engine/job.h"
#include "calib/engine/metrics.h"
#include "problems/problem_builder.h"

namespace calib {

struct Metrics {
  ErrorStats all;                      // every sample of every dataset
  std::vector<ErrorStats> per_dataset; // job.datasets order
  bool has_held_out = false;
  ErrorStats held_out;                 // model vs truth on held-out configurations
  bool has_truth = false;
  double length_error_rms_m = 0;       // free, observed lengths vs truth
  double angle_error_rms_rad = 0;      // free, observed angles vs truth
};

struct TrialResult {
  std::vector<std::vector<double>> initial, final;  // per parameter block
  Metrics before, after;
  double initial_cost = 0, final_cost = 0;
  int iterations = 0;
  bool converged = false;
  std::string termination;  // Ceres termination type
  std::string message;
  double time_s = 0;
};

struct RunResult {
  std::vector<TrialResult> trials;
  int best = -1;            // lowest final cost among converged trials
  int num_residuals = 0;
  PerCoordinate<bool> observed;  // coordinate read by a residual
};

// The job's solver options as Ceres options (silent; no callbacks).
ceres::Solver::Options ToCeresOptions(const SolverOptions& options);

class Calibration {
 public:
  // Loads every dataset through its registered builder.
  Calibration(const Job& job, bool verbose);
  const Job& job() const { return job_; }
  const std::vector<std::unique_ptr<ProblemBuilder>>& builders() const { return builders_; }
  // The first dataset's simulated truth, or nullptr.
  const RobotModel* truth() const;

  // Solves from every start with the free values of `set` (the job's, or with
  // dependent values fixed).
  RunResult Run(const ParameterSet& set) const;
  RunResult Run() const { return Run(job_.parameters); }
  // Throws InputError when the data give fewer residuals (priors included)
  // than `set` has free parameters read by them.
  void RequireEnoughResiduals(const ParameterSet& set) const;
  // Parameter errors against truth are over the free values of `set` that a residual reads.
  Metrics Evaluate(const RobotModel& model, const ParameterSet& set, const PerCoordinate<bool>& observed) const;
  // Copy of the nominal model carrying a trial's values.
  RobotModel WithValues(const std::vector<std::vector<double>>& values) const;

 private:
  // num_residuals and observed of a run, from a scratch problem.
  RunResult Observe() const;
  TrialResult RunTrial(int trial, const ParameterSet& set, const PerCoordinate<bool>& observed) const;
  Job job_;
  bool verbose_;
  std::vector<std::unique_ptr<ProblemBuilder>> builders_;
};

}  // namespace calib
