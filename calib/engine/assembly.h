// The one assembly of a ceres::Problem from a calibration problem: every
// dataset's residual blocks over a value store, then the parameter set's
// masks, manifolds, bounds and priors. Solving, the identification Jacobian,
// the covariance, Monte Carlo and pose selection all build their problems here.
#pragma once

#include <ceres/problem.h>

#include <Eigen/Core>
#include <memory>
#include <vector>

#include "calib/engine/calibration_problem.h"
#include "calib/engine/parallel_evaluation.h"

namespace calib {

struct Assembly {
  // With evaluation threads: the builders' problem (it owns the cost
  // functions, losses and manifolds) and the cache that fills in parallel;
  // declared before `problem`, which refers to both and so goes first.
  std::unique_ptr<ceres::Problem> staging;
  std::unique_ptr<ParallelEvaluation> evaluation;
  std::unique_ptr<ceres::Problem> problem;
  // The measurement residual blocks, dataset after dataset, in sample order
  // (priors are not among them), and the dataset of each.
  std::vector<ceres::ResidualBlockId> measurements;
  std::vector<int> dataset_of;
  // Coordinates of the blocks some residual reads.
  PerCoordinate<bool> observed;
  // The per-sample unknowns of builders that have them (NuisanceSize), zero
  // at the start, and per measurement its block (null: none) and size.
  std::vector<std::vector<double>> nuisance_values;
  std::vector<double*> nuisance_of;
  std::vector<int> nuisance_size;
};

// The rows of a residual block with its nuisance columns N (rows x k, full
// column rank) eliminated: a (rows - k) x rows matrix P with orthonormal
// rows spanning the complement of N's columns, so that |P r|^2 =
// min_delta |r + N delta|^2 and (P J)^T (P J) is the information of the
// other parameters once delta is marginalised (the Schur complement).
Eigen::MatrixXd EliminationProjector(const Eigen::MatrixXd& N);

struct AssemblyOptions {
  bool constraints = true;  // priors and bounds (false: the data alone)
  ResidualOptions residuals;
  // Threads evaluating the residual blocks (calib/engine/parallel_evaluation.h);
  // 0: the problem's solver.num_threads. Results do not depend on it.
  int threads = 0;
  // The measurements alone, without priors and bounds.
  static AssemblyOptions DataAlone() {
    AssemblyOptions o;
    o.constraints = false;
    return o;
  }
};

// `values` must outlive the assembly: its blocks are the parameter blocks.
Assembly Assemble(const CalibrationProblem& problem,
                  const ParameterSet& set,
                  ParameterValues* values,
                  const AssemblyOptions& options = {});

}  // namespace calib
