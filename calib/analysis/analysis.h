// Observability and identifiability analysis on the identification Jacobian:
// singular values, rank, observability indices O1-O5, the parameter
// combinations the data cannot see (in parameter names and physical units), a
// base (identifiable) parameter set by pivoted QR with the dependent ones
// expressed in it, and the covariance of the identifiable parameters.
#pragma once

#include <Eigen/Core>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "calib/analysis/bias_correction.h"
#include "calib/engine/analysis_options.h"
#include "calib/engine/calibration_problem.h"
#include "calib/engine/parameters.h"
#include "calib/engine/solve.h"
#include "models/base/reporter.h"

namespace calib {

// One column of the identification Jacobian: a free tangent coordinate.
struct FreeColumn {
  int block = -1;
  int coord = -1;  // tangent coordinate within the block
  int index = -1;  // position in Coordinates(model)
  std::string name;
  bool length = false;  // metres, else radians
  bool setup = false;   // a value of the measurement set-up (CalibrationProblem::setup)
  double scale = 1;     // column scale D_j: J_scaled = J * D
};

// The whitened Jacobian of the measurement residuals (no priors, no loss)
// with respect to the free values, evaluated at `at`.
struct IdentificationJacobian {
  Eigen::MatrixXd J;  // rows: residuals (3 per sample); columns: free values
  Eigen::VectorXd r;  // the whitened residuals at `at`, rows as J's
  std::vector<FreeColumn> columns;
  std::vector<Eigen::MatrixXd> sample_to_metres;  // per sample: whitened rows -> metres
  std::vector<int> sample_of_row;                 // global sample index of each row
  int num_samples = 0;
  double cost = 0;  // 1/2 |r|^2 of the measurement residuals at `at`
  // Per sample, its own unknowns (joint corrections, in its path's variable
  // order) where the Jacobian is taken: at their best for `at` (empty: none).
  std::vector<std::vector<double>> nuisance;
};

// Throws InputError when no free value is read by any dataset.
IdentificationJacobian ComputeIdentificationJacobian(const CalibrationProblem& problem,
                                                     const ParameterValues& at,
                                                     const ParameterSet& set);

struct Term {
  std::string name;
  double coefficient = 0;
};

// A direction in parameter space, in physical units (m, rad), largest term 1.
struct Combination {
  std::vector<Term> terms;
  double singular_value = 0;  // |J_scaled v| / |v| for the scaled direction v
  std::string words;
};

struct DependentParameter {
  std::string name;
  std::vector<Term> expression;  // its column = sum coefficient * base column (physical units)
  double fit_residual = 0;       // relative residual of that expression
};

struct ObservabilityIndices {
  double O1 = 0, O2 = 0, O3 = 0, O4 = 0, O5 = 0;
};
// The indices of singular values sigma_1 >= ... of `rank` (O1 and O5 are 0
// below full rank).
ObservabilityIndices ComputeIndices(const Eigen::VectorXd& singular_values, int num_poses, int rank);

struct Identifiability {
  std::string scaling;
  double relative_tolerance = 0;
  double absolute_tolerance = 0;
  int num_residuals = 0;
  int num_poses = 0;
  std::vector<FreeColumn> columns;
  Eigen::VectorXd singular_values;
  int rank = 0;
  std::string rank_decided_at = "here";     // or "initial values": the job's one decision, reused
  ObservabilityIndices observability;       // all free parameters
  ObservabilityIndices observability_base;  // the identifiable (base) set
  std::vector<Combination> unidentifiable;
  std::vector<Combination> weakly_identifiable;
  std::vector<int> base;       // column indices, in pivot order
  std::vector<int> dependent;  // column indices
  std::vector<DependentParameter> dependents;
  Eigen::MatrixXd beta;             // base x dependent, physical: J_d = sum_k beta(k, d) J_base[k]
  Eigen::MatrixXd scaled_jacobian;  // J * D, for pose selection and reports
  std::vector<int> sample_of_row;   // global sample index of each row of scaled_jacobian
};

// `decision`: an analysis of the same free set made earlier (at the initial
// values); its rank and base set are kept, so that a job makes one rank
// decision and reports it everywhere.
Identifiability AnalyzeIdentifiability(const IdentificationJacobian& jacobian,
                                       const ParameterSet& set,
                                       const AnalysisOptions& options,
                                       const Identifiability* decision = nullptr);

struct CovarianceReport {
  bool ok = false;
  std::string message;
  std::vector<std::string> parameters;
  Eigen::MatrixXd covariance;  // physical units
  Eigen::VectorXd std;
  Eigen::MatrixXd correlation;
  std::vector<std::string> conditional_on;  // held fixed (dependent) values
  double variance_factor = 1;               // 2 cost / (m - rank)
  bool scaled = false;                      // covariance multiplied by variance_factor
  // Predicted 3-D end-effector position std sqrt(trace(J_p C J_p^T)) over the samples [m].
  double position_std_mean_m = 0, position_std_median_m = 0, position_std_max_m = 0;
};

// Covariance of the free values of `set` (which must be identifiable: fix the
// dependent ones first) at `at`, the inverse of the information by an SVD of
// the Jacobian (columns in layout order); `held` names the values
// that were fixed for it.
CovarianceReport ComputeCovariance(const CalibrationProblem& problem,
                                   const ParameterValues& at,
                                   const ParameterSet& set,
                                   const std::vector<std::string>& held);

// What the data can determine of each base parameter of `id` when the
// dependent values sit at their values in `at` while the truth has its own:
// the estimate the same problem reaches on noise-free data (every
// measurement replaced by what `truth` predicts at its recorded
// configuration), solved from `at` with the dependent values held there.
// Base estimates scatter around these, not around the truth. To first order
// b_truth + sum_d beta(b, d) (d_truth - d_at); the solve stays exact when a
// dependent value drifted far (the seed-1 Exp 1 offsets: 0.07 rad, where the
// first order is off by 0.03 rad, 20 standard deviations). Values in the
// convention of CoordinateValues(., problem.initial), id.base order; empty
// when the noise-free solve does not converge. Values the job holds fixed
// stay at `at`'s too: when the truth differs there (links the job does not
// calibrate), the noise-free fit cannot reach zero, and the rms of its
// errors, `model_error_rms_m`, is the model error the estimate carries on
// top of its noise (a bias no covariance describes).
struct TruthEquivalentResult {
  std::vector<double> values;
  double model_error_rms_m = 0;
};
TruthEquivalentResult TruthEquivalent(const CalibrationProblem& problem,
                                      const ParameterSet& set,
                                      const Identifiability& id,
                                      const ParameterValues& truth,
                                      const ParameterValues& at);

// `set` with the dependent values of `id` fixed.
ParameterSet FixDependent(const ParameterSet& set, const Identifiability& id);

// Identifiability of `set` at `at`, and the covariance of its identifiable
// part (the dependent values held fixed).
struct Analysis {
  Identifiability identifiability;
  CovarianceReport covariance;
};
Analysis AnalyzeAt(const CalibrationProblem& problem, const ParameterValues& at, const ParameterSet& set);

// The free set a job solves: its own, or with identifiability.auto_fix and
// a rank-deficient `before` (at the initial values), with the dependent values
// fixed (their names into `auto_fixed`).
ParameterSet SolvedSet(const CalibrationProblem& problem,
                       const Identifiability& before,
                       std::vector<std::string>* auto_fixed);

// What each dataset adds to a job of several: the identification Jacobian at
// `at` without that dataset's rows, scaled as in `full` and over full's base
// (identifiable) set: the rank left, O1 there, and how much larger the
// confidence region of the base set grows without it (the ratio of volumes,
// det(J^T J)^-1/2; infinite when the rank falls).
struct DatasetContribution {
  std::string name;
  int samples = 0;
  int rank_without = 0;                   // of the base set's columns
  double O1_without = 0;                  // over the base set (0 below full rank)
  double volume_ratio = 0;                // confidence-region volume without / with; inf below full rank
  double volume_ratio_per_parameter = 0;  // its n-th root: the typical std growth per base parameter
};
std::vector<DatasetContribution> DatasetContributions(const CalibrationProblem& problem,
                                                      const ParameterValues& at,
                                                      const ParameterSet& set,
                                                      const Identifiability& full);

// `calib run`: the identifiability of the job's free set at the initial values
// (a loud warning when rank-deficient; with auto_fix the dependent values are
// fixed), the solve, and the analysis again at the solution.
struct AnalyzedRun {
  Identifiability before;  // at the initial values: the job's rank decision
  RunResult run;
  std::vector<std::string> auto_fixed;
  ParameterSet solved_set;  // the free set actually solved
  Analysis at_solution;     // over the job's free set
  // With analysis.bias_correction_draws: the bias removed from the best
  // start's estimate (its final values and errors are the corrected ones).
  std::optional<BiasEstimate> bias;
};
// `warn`: report the rank-deficiency warning (always on in the CLI; studies
// that run many subsets turn it off). Throws InputError when the data give
// fewer residuals than free parameters.
AnalyzedRun RunAndAnalyze(const CalibrationProblem& problem, Reporter& reporter, bool warn = true);

nlohmann::json IdentifiabilityJson(const Identifiability& id,
                                   const CovarianceReport& covariance,
                                   const std::vector<std::string>& auto_fixed);

}  // namespace calib
