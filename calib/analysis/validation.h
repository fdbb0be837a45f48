// Validation without a simulated truth: refits of the job without some of
// its samples, scored on the samples they did not see. A `split` holds back
// a seeded fraction of every dataset once; `cross_validation` holds back
// each of k seeded folds in turn, so that every sample is predicted by a fit
// that did not see it. Next to each dataset's measured held-out error stands
// the error the fit's covariance predicts for it,
//
//   predicted rms = sqrt(mean_i [ tr(Sigma_i) + tr(J_i C J_i^T) ]),
//
// Sigma_i the sample's noise (times the variance factor when the noise was
// not stated: 3 sigma-hat^2 for a point), J_i its Jacobian in metres, C the
// refit's covariance. The calibrated model of the run itself is fit to every
// sample; validation only says how well such a fit carries to new data.
#pragma once

#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include "calib/engine/calibration_problem.h"
#include "models/base/reporter.h"

namespace calib {

struct HeldOutStats {
  std::string dataset;
  int samples = 0;   // held-out samples scored
  double rms_m = 0;  // sqrt(mean e^2) of the kind's error (a point's distance, a plane's distance)
  double mean_m = 0;
  // The covariance-predicted rms over the samples it applies to (NaN: none;
  // a sample whose own unknown, e.g. a contact, no refit saw is left out).
  double predicted_rms_m = std::numeric_limits<double>::quiet_NaN();
  int predicted_samples = 0;
  int own_refitted = 0;  // own values (contacts, planes) fitted on held-out samples, robot held
};

struct ValidationResult {
  ValidationOptions options;
  int fits = 0;
  std::vector<HeldOutStats> datasets;  // problem.datasets order
  HeldOutStats all;                    // every dataset together ("all")
};

// Throws InputError when a refit does not converge or leaves too few samples.
ValidationResult Validate(const CalibrationProblem& problem, const ValidationOptions& options, Reporter& reporter);

}  // namespace calib
