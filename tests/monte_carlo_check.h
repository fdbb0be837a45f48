// Monte Carlo against the Cramer-Rao bound, as the kind tests check it: every
// draw converges and the NEES lies in its band.
#pragma once

#include <gtest/gtest.h>

#include "calib/analysis/monte_carlo.h"
#include "calib/engine/calibration_problem.h"
#include "models/base/reporter.h"

namespace calib::test {

// The study `o` of `problem`: every draw converged, over `num_parameters`
// identifiable values, with the NEES inside its band. Returns the result for
// the caller's further checks.
inline MonteCarloResult ExpectNeesInBand(const CalibrationProblem& problem,
                                         const MonteCarloOptions& o,
                                         int num_parameters) {
  const MonteCarloResult r = RunMonteCarlo(problem, o, SilentReporter());
  EXPECT_EQ(r.converged, o.draws);
  EXPECT_EQ(r.num_parameters, num_parameters);
  EXPECT_GE(r.nees, r.nees_band_lo);
  EXPECT_LE(r.nees, r.nees_band_hi);
  return r;
}

}  // namespace calib::test
