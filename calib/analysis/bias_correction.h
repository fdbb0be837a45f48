// Bias correction by the parametric bootstrap (Efron & Tibshirani 1993, ch.
// 10): K datasets drawn from the estimate itself, at the recorded
// configurations, with each sample's stated noise and each dataset's stated
// encoder noise on the recorded angles, each solved from the estimate; the
// mean of those estimates minus the estimate is the estimator's bias there,
// and the corrected estimate is the estimate minus it.
//
// What it removes: the pull that least squares has when the regressors are
// noisy (the recorded joint angles, whose noise enters each point's
// covariance but also the Jacobian the fit weighs it by) and where the model
// bends within the estimate's uncertainty. For the seed-000 self-touch job
// with propagated encoder noise (examples/seed1/exp1.json) that pull is up to
// 0.9 sigma on some link lengths (build/bin/cramer_rao --encoder_sigma_deg
// 0.1 shows it). What it cannot remove: a bias the stated noise model does
// not describe.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <vector>

#include "calib/engine/calibration_problem.h"
#include "calib/engine/parameters.h"

namespace calib {

struct BiasEstimate {
  int draws = 0;
  int converged = 0;
  uint64_t seed = 1;
  std::vector<std::string> parameters;  // the corrected values (an identifiable set)
  std::vector<int> coordinates;         // their indices in Coordinates(layout)
  Eigen::VectorXd bias;                 // mean of the redrawn estimates - the estimate, physical units
  Eigen::VectorXd standard_error;       // of that mean (spread / sqrt(converged))
};

// `set` must be identifiable at `estimate` (the dependent values fixed);
// throws InputError when fewer than half the draws converge.
BiasEstimate EstimateBias(const CalibrationProblem& problem,
                          const ParameterValues& estimate,
                          const ParameterSet& set,
                          int draws,
                          uint64_t seed,
                          int threads);

// `estimate` minus the bias, on the corrected values' tangent coordinates.
ParameterValues CorrectBias(const CalibrationProblem& problem,
                            const ParameterValues& estimate,
                            const BiasEstimate& bias);

}  // namespace calib
