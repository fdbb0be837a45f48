// Problem -> Solve -> Result: assembles one ceres::Problem from a calibration
// problem, solves it from one or more starts, and evaluates every start before
// and after against the data and, for simulated data, against the true robot.
#pragma once

#include <ceres/solver.h>

#include <string>
#include <vector>

#include "calib/engine/calibration_problem.h"
#include "calib/engine/metrics.h"
#include "models/base/reporter.h"

namespace calib {

struct Metrics {
  ErrorStats all;                       // every sample of every dataset
  std::vector<ErrorStats> per_dataset;  // problem.datasets order
  bool has_held_out = false;
  ErrorStats held_out;  // model vs truth on held-out configurations
  bool has_truth = false;
  double length_error_rms_m = 0;   // free, observed lengths vs truth
  double angle_error_rms_rad = 0;  // free, observed angles vs truth
};

// How one Ceres solve ended: its costs, its steps and why it stopped.
struct SolveOutcome {
  double initial_cost = 0, final_cost = 0;
  int iterations = 0;       // Ceres' iterations after the initial evaluation
  std::string termination;  // Ceres' termination type
  std::string message;      // Ceres' message
  bool converged = false;
};
SolveOutcome Outcome(const ceres::Solver::Summary& summary);

// The outcome under the names every file that reports a solve gives it:
// initial_cost, final_cost, iterations, termination.
nlohmann::json OutcomeJson(const SolveOutcome& s);

// The outcome (SolveOutcome) is the start's solve.
struct TrialResult : SolveOutcome {
  ParameterValues initial, final;
  Metrics before, after;
  double time_s = 0;
  // 2 cost / (residuals - free parameters): ~1 when the residuals match the
  // stated noise (0 when there are no degrees of freedom left).
  double variance_factor = 0;
  // Why the start ended as it did and what to change, in words (see
  // DiagnoseTrial); empty when nothing looks wrong.
  std::string diagnosis;
};

struct RunResult {
  std::vector<TrialResult> trials;
  int best = -1;  // lowest final cost among converged trials
  int num_residuals = 0;
  PerCoordinate<bool> observed;  // coordinate read by a residual
};

// What one Ceres solve reports that the benches keep: its outcome, the split
// of its time and its Jacobian evaluations.
struct SolveSummary : SolveOutcome {
  // Preprocessing (Ceres' checks and the reduced program), evaluating
  // residuals alone, residuals and J, solving the linear systems.
  double preprocessor_s = 0, residual_s = 0, jacobian_s = 0, linear_solver_s = 0;
  int jacobian_evaluations = 0;
};
SolveSummary Summarize(const ceres::Solver::Summary& summary);

// The outcome (OutcomeJson) and the steps under the names every bench file
// gives them: linear_solver_s, jacobian_evaluations.
nlohmann::json StepsJson(const SolveSummary& s);

// The solver options as Ceres options (silent; no callbacks).
ceres::Solver::Options ToCeresOptions(const SolverOptions& options);

// The values start `trial` begins from: the initial values, perturbed by the
// seed's eq. (4) for trial's own draw when the problem asks for it, clamped
// into the bounds.
ParameterValues StartValues(const CalibrationProblem& problem,
                            const ParameterSet& set,
                            const PerCoordinate<bool>& observed,
                            int trial);

// Above this variance factor with the noise stated, a converged start is
// called suspect (residuals more than ~3x the stated noise).
constexpr double kSuspectVarianceFactor = 10.0;
// Below this (with 50 or more degrees of freedom, so that chance is out) the
// parameters fit the noise: weakly identifiable directions drift.
constexpr double kOverfitVarianceFactor = 0.25;

// Why a start ended as it did and what to change, from Ceres' summary: the
// iteration budget used up while the cost still falls (raise it, or dogleg),
// an evaluation that failed (NaN in the data or the start), or convergence
// to residuals far above the stated noise (a local minimum from a far start,
// a noise statement too small, a model misfit) or far below it (the free
// parameters fit the noise). Empty when nothing looks wrong.
std::string DiagnoseTrial(const SolverOptions& solver,
                          const ceres::Solver::Summary& summary,
                          bool noise_stated,
                          double variance_factor);

// Number of measurement residuals and the coordinates some residual reads.
RunResult Observe(const CalibrationProblem& problem);

// Throws InputError when the data give fewer residuals (priors included) than
// `set` has free parameters read by them, or when no free parameter is read.
void RequireEnoughResiduals(const CalibrationProblem& problem, const ParameterSet& set);

// Solves from every start with the free values of `set` (the problem's, or
// with dependent values fixed); per-iteration progress through `reporter`.
RunResult Run(const CalibrationProblem& problem, const ParameterSet& set, Reporter& reporter);

// Errors of `values` on every sample, per dataset, on held-out configurations
// (simulated data) and, against the truth, over the free values of `set` that a
// residual reads.
Metrics Evaluate(const CalibrationProblem& problem,
                 const ParameterValues& values,
                 const ParameterSet& set,
                 const PerCoordinate<bool>& observed);

// One sample's error under two sets of values (before and after a fit).
struct SampleResidual {
  int dataset = 0, sample = 0;       // sample index within its dataset
  double before_m = 0, after_m = 0;  // the kind's error (a point's distance, a plane's |distance|)
  double whitened = 0;               // |W r| after: in units of the stated noise (sqrt(chi^2_k))
  int dimension = 0;                 // residuals of the sample (3 for a point, 1 for a plane)
};
// Every dataset's samples, in dataset and sample order.
std::vector<SampleResidual> PerSampleResiduals(const CalibrationProblem& problem,
                                               const ParameterValues& before,
                                               const ParameterValues& after);

// A (calibrated) model scored on measurements it was not fitted to (`calib
// evaluate`): the robot held; the datasets' own unknowns that are free (a
// closed loop's contact points) re-estimated first, since no model predicts
// them. Throws InputError when that solve does not converge.
struct ModelEvaluation {
  Metrics metrics;                        // the samples' errors (and held-out vs a truth)
  std::vector<SampleResidual> residuals;  // before: the datasets' own initial values; after: fitted
  int own_fitted = 0;                     // own values re-estimated
  double variance_factor = 0;             // sum |W r|^2 / (residuals - own_fitted)
  bool noise_stated = true;
};
ModelEvaluation EvaluateModel(const CalibrationProblem& problem, Reporter& reporter);

// Every dataset's per-sample errors under `values`, one list [m].
std::vector<double> AllSampleErrors(const CalibrationProblem& problem, const ParameterValues& values);

}  // namespace calib
