// Statistical validation against the Cramer-Rao bound (docs/reference.md §7): fixed
// poses and true parameters, K draws of fresh measurement noise, one solve per
// draw, and the sample statistics of the estimates against the bound
// sigma^2 (J^T J)^-1 of the identifiable parameters.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include "calib/engine/calibration_problem.h"
#include "models/base/reporter.h"

namespace calib {

struct MonteCarloOptions {
  int draws = 200;  // K
  uint64_t seed = 1;
  double encoder_sigma_rad = 0;  // > 0: also perturb the recorded angles (errors in variables)
  int threads = 1;               // draws solved concurrently (each draw's noise has its own seed)
  bool IsValid(std::string* error) const;
};

struct ParameterStats {
  std::string name;
  double crlb_std = 0;  // sqrt(P_ii)
  double sample_std = 0;
  double variance_ratio = 0;  // sample variance / P_ii
  double bias_sigma = 0;      // mean error / sqrt(P_ii)
  double coverage = 0;        // fraction of |e_i| <= 1.96 sqrt(P_ii)
};

struct MonteCarloResult {
  int draws = 0;
  int converged = 0;
  int num_parameters = 0;          // identifiable (base) parameters estimated
  std::vector<std::string> fixed;  // dependent values held at truth
  std::vector<ParameterStats> parameters;
  double ratio_band_lo = 0, ratio_band_hi = 0;  // 1 -+ 1.96 sqrt(2 / (K - 1))
  double bias_band = 0;                         // 1.96 / sqrt(K)
  double coverage_band_lo = 0, coverage_band_hi = 0;
  double nees = 0;                            // mean over draws of e^T P^-1 e
  double nees_band_lo = 0, nees_band_hi = 0;  // chi^2_{K n} 2.5 % / 97.5 % quantiles / K
  // nees = nees_bias + nees_spread: the mean error m^T P^-1 m (about n / K
  // without a bias) and the scatter about it, whose band is that of
  // chi^2_{(K-1) n} / K. A NEES above its band with the spread inside says
  // the covariance is right and the estimator biased (a nonlinear model at
  // its noise: the bias falls with the noise squared).
  double nees_bias = 0, nees_spread = 0;
  double nees_spread_band_lo = 0, nees_spread_band_hi = 0;
  double whitened_cost = 0;  // mean 2 cost / (m - n)
  // The error of what each draw's estimate predicts at the datasets' held-out
  // configurations against the truth, rms over draws and configurations [m]
  // (NaN without held-out configurations): the accuracy a calibration from
  // these poses reaches, which the covariance predicts (calib plan).
  double held_out_rms_m = std::numeric_limits<double>::quiet_NaN();
  int held_out_points = 0;  // per draw
  int ratios_in_band = 0;
};

// Runs the study on the problem's datasets (noise stated, a simulated truth,
// no priors): every draw resamples every dataset's measurements.
MonteCarloResult RunMonteCarlo(const CalibrationProblem& problem, const MonteCarloOptions& options, Reporter& reporter);

// The standard normal quantile (inverse CDF) for any p in (0, 1), to about
// machine precision; throws std::invalid_argument outside.
double NormalQuantile(double p);
// chi^2 quantile by the Wilson-Hilferty approximation (accurate to ~1e-3
// relative for nu > 30), for any p in (0, 1).
double ChiSquareQuantile(double nu, double p);

std::string MonteCarloTable(const MonteCarloResult& r);

}  // namespace calib
