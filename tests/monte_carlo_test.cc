// The covariance the engine reports is the Cramér-Rao bound of the seed-1
// problem: Monte Carlo over fresh Gaussian noise agrees with it, and detects
// unmodelled encoder noise (a negative control: the check can fail).
#include "calib/analysis/monte_carlo.h"

#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>

#include "calib/engine/job.h"
#include "tests/test_util.h"

namespace calib {
namespace {

// The seed-1 job (examples/seed1/exp1.json).
CalibrationProblem Exp1() { return LoadJob(test::Source("examples/seed1/exp1.json"), SilentReporter()); }

// Monte Carlo of Exp 1: `draws` draws from seed 7, the recorded angles
// perturbed by `encoder_sigma_deg`.
MonteCarloResult Exp1Draws(int draws, double encoder_sigma_deg) {
  const CalibrationProblem job = Exp1();
  MonteCarloOptions o;
  o.draws = draws;
  o.seed = 7;
  o.encoder_sigma_rad = encoder_sigma_deg * M_PI / 180;
  return RunMonteCarlo(job, o, SilentReporter());
}

TEST(MonteCarlo, ChiSquareQuantilesAreAccurate) {
  // Reference values of the chi^2 distribution (tables): nu = 100, at the
  // band's quantiles and at others (the approximation once knew only 2.5 and
  // 97.5 %).
  EXPECT_NEAR(ChiSquareQuantile(100, 0.975), 129.561, 0.05);
  EXPECT_NEAR(ChiSquareQuantile(100, 0.025), 74.222, 0.05);
  EXPECT_NEAR(ChiSquareQuantile(100, 0.95), 124.342, 0.05);
  EXPECT_NEAR(ChiSquareQuantile(100, 0.05), 77.929, 0.05);
  EXPECT_NEAR(ChiSquareQuantile(100, 0.99), 135.807, 0.06);
  EXPECT_NEAR(ChiSquareQuantile(100, 0.5), 99.334, 0.02);
  EXPECT_THROW(ChiSquareQuantile(100, 1.5), std::invalid_argument);
}

TEST(MonteCarlo, NormalQuantilesMatchTheCdf) {
  EXPECT_NEAR(NormalQuantile(0.975), 1.959963984540054, 1e-12);
  EXPECT_NEAR(NormalQuantile(0.5), 0.0, 1e-15);
  EXPECT_NEAR(NormalQuantile(0.995), 2.5758293035489004, 1e-12);
  EXPECT_NEAR(NormalQuantile(1e-6), -4.753424308822899, 1e-10);
  // Round trip through the CDF over the whole range.
  for (double p : {1e-10, 0.001, 0.02, 0.3, 0.7, 0.98, 0.999}) {
    EXPECT_NEAR(0.5 * std::erfc(-NormalQuantile(p) / std::sqrt(2.0)), p, 1e-13 + 1e-12 * p) << p;
  }
}

TEST(MonteCarlo, SeedProblemMatchesTheCramerRaoBound) {
  // The bundled data state the skin's noise along and across it and the
  // encoders' (propagated into each point's covariance); the draws perturb
  // the measured points by the skin's noise and the recorded angles by the
  // encoders'. The scatter of the estimates is the bound's; their mean is
  // off the truth by a little more than chance (the nonlinear model at this
  // noise: 2.4 against n/K = 0.47 in P^-1 units, which falls to chance with
  // a tenth of the noise), so the NEES itself sits just above its band.
  const MonteCarloResult r = Exp1Draws(100, 0.1);
  EXPECT_EQ(r.converged, 100);
  EXPECT_EQ(r.num_parameters, 47);  // the dependent value is held at truth
  EXPECT_GE(r.nees_spread, r.nees_spread_band_lo);
  EXPECT_LE(r.nees_spread, r.nees_spread_band_hi);
  EXPECT_NEAR(r.nees, r.nees_bias + r.nees_spread, 1e-9);
  double mean_ratio = 0, mean_coverage = 0;
  for (const ParameterStats& s : r.parameters) {
    mean_ratio += s.variance_ratio / r.parameters.size();
    mean_coverage += s.coverage / r.parameters.size();
  }
  EXPECT_NEAR(mean_ratio, 1.0, 0.06);
  EXPECT_NEAR(mean_coverage, 0.95, 0.02);
  EXPECT_NEAR(r.whitened_cost, 1.0, 0.03);
  EXPECT_GE(r.ratios_in_band, 42);  // a 95 % band: ~2.4 of 47 outside by chance
}

TEST(MonteCarlo, UnmodelledEncoderNoiseMakesTheBoundOptimistic) {
  const MonteCarloResult r = Exp1Draws(60, 0.2);
  EXPECT_GT(r.nees, r.nees_band_hi);
  EXPECT_GT(r.whitened_cost, 1.2);
}

TEST(MonteCarlo, ThreadsShareTheDrawsWithoutChangingTheResult) {
  // Every draw has its own noise stream: one thread or two, the same study.
  const CalibrationProblem job = Exp1();
  MonteCarloOptions o;
  o.draws = 12;
  o.seed = 3;
  const MonteCarloResult one = RunMonteCarlo(job, o, SilentReporter());
  o.threads = 2;
  const MonteCarloResult two = RunMonteCarlo(job, o, SilentReporter());
  ASSERT_EQ(one.converged, 12);
  ASSERT_EQ(two.converged, one.converged);
  EXPECT_EQ(two.nees, one.nees);
  EXPECT_EQ(two.whitened_cost, one.whitened_cost);
  ASSERT_EQ(two.parameters.size(), one.parameters.size());
  for (size_t j = 0; j < one.parameters.size(); ++j) {
    EXPECT_EQ(two.parameters[j].sample_std, one.parameters[j].sample_std) << one.parameters[j].name;
  }
}

}  // namespace
}  // namespace calib
