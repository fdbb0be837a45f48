#include "calib/analysis/monte_carlo.h"

#include <ceres/ceres.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <mutex>
#include <random>
#include <sstream>
#include <stdexcept>

#include "calib/analysis/analysis.h"
#include "calib/engine/assembly.h"
#include "calib/engine/concurrent.h"
#include "models/base/errors.h"
#include "models/base/interrupt.h"

namespace calib {

bool MonteCarloOptions::IsValid(std::string* error) const {
  if (draws < 10) {
    *error = "draws must be >= 10 (the bands assume many draws; use >= 200)";
    return false;
  }
  if (threads < 1 || threads > 256) {
    *error = "threads must be in [1, 256]";
    return false;
  }
  if (!(encoder_sigma_rad >= 0)) {
    *error = "encoder_sigma_rad must be >= 0";
    return false;
  }
  return true;
}

double NormalQuantile(double p) {
  if (!(p > 0 && p < 1)) throw std::invalid_argument("NormalQuantile: p must lie in (0, 1)");
  // Acklam's rational approximation (relative error < 1.2e-9), then one Halley
  // step on erfc, which brings it to about machine precision.
  static const double a[] = {-3.969683028665376e+01,
                             2.209460984245205e+02,
                             -2.759285104469687e+02,
                             1.383577518672690e+02,
                             -3.066479806614716e+01,
                             2.506628277459239e+00};
  static const double b[] = {-5.447609879822406e+01,
                             1.615858368580409e+02,
                             -1.556989798598866e+02,
                             6.680131188771972e+01,
                             -1.328068155288572e+01};
  static const double c[] = {-7.784894002430293e-03,
                             -3.223964580411365e-01,
                             -2.400758277161838e+00,
                             -2.549732539343734e+00,
                             4.374664141464968e+00,
                             2.938163982698783e+00};
  static const double d[] = {
      7.784695709041462e-03, 3.224671290700398e-01, 2.445134137142996e+00, 3.754408661907416e+00};
  const double p_low = 0.02425;
  double x;
  if (p < p_low || p > 1 - p_low) {
    const double q = std::sqrt(-2 * std::log(p < p_low ? p : 1 - p));
    x = (((((c[0] * q + c[1]) * q + c[2]) * q + c[3]) * q + c[4]) * q + c[5]) /
        ((((d[0] * q + d[1]) * q + d[2]) * q + d[3]) * q + 1);
    if (p > 1 - p_low) x = -x;
  } else {
    const double q = p - 0.5, r = q * q;
    x = (((((a[0] * r + a[1]) * r + a[2]) * r + a[3]) * r + a[4]) * r + a[5]) * q /
        (((((b[0] * r + b[1]) * r + b[2]) * r + b[3]) * r + b[4]) * r + 1);
  }
  const double e = 0.5 * std::erfc(-x / std::sqrt(2.0)) - p;
  const double u = e * std::sqrt(2 * M_PI) * std::exp(x * x / 2);
  return x - u / (1 + x * u / 2);
}

double ChiSquareQuantile(double nu, double p) {
  // Wilson & Hilferty (1931): (X/nu)^(1/3) ~ N(1 - 2/(9 nu), 2/(9 nu)).
  if (!(nu > 0)) throw std::invalid_argument("ChiSquareQuantile: nu must be positive");
  const double z = NormalQuantile(p);
  const double h = 2.0 / (9.0 * nu);
  return nu * std::pow(1.0 - h + z * std::sqrt(h), 3.0);
}

namespace {

// The truth the study draws around; the checks are those under which the
// covariance is the Cramér-Rao bound the study tests.
ParameterValues CheckedTruth(const CalibrationProblem& problem, const MonteCarloOptions& options) {
  std::string error;
  if (!options.IsValid(&error)) throw InputError("monte carlo: " + error);
  const std::optional<ParameterValues> truth_values = TruthValues(problem);
  if (!truth_values) throw InputError(WhereOf(problem) + ": the Monte Carlo study needs a dataset with a truth");
  for (const Dataset& d : problem.datasets) {
    if (!d.builder->noise_stated()) throw InputError(d.spec.path.string() + ": the noise must be stated");
  }
  for (const auto& block : problem.parameters.prior) {
    for (const Prior& p : block) {
      if (p.active) throw InputError(WhereOf(problem) + ": priors change the bound; remove them for this study");
    }
  }
  return *truth_values;
}

// The sum of squared distances between what `values` and `truth` predict at
// every dataset's held-out configurations; their number into `points`.
double HeldOutSquaredError(const CalibrationProblem& problem,
                           const ParameterValues& values,
                           const ParameterValues& truth,
                           int* points) {
  double sq = 0;
  *points = 0;
  for (size_t d = 0; d < problem.datasets.size(); ++d) {
    const Dataset& ds = problem.datasets[d];
    if (ds.held_out.empty()) continue;
    const int k = static_cast<int>(d);
    const std::vector<Eigen::Vector3d> a = ds.builder->PredictPoints(DatasetView(problem, k, values), ds.held_out);
    const std::vector<Eigen::Vector3d> t = ds.builder->PredictPoints(DatasetView(problem, k, truth), ds.held_out);
    for (size_t i = 0; i < a.size() && i < t.size(); ++i) sq += (a[i] - t[i]).squaredNorm();
    *points += static_cast<int>(std::min(a.size(), t.size()));
  }
  return sq;
}

// Fresh measurements of the same poses; the solve starts at the truth. False
// when it does not converge.
bool SolveDraw(const CalibrationProblem& problem,
               const ParameterSet& set,
               const ParameterValues& truth,
               const ceres::Solver::Options& solver,
               double encoder_sigma_rad,
               std::mt19937_64* rng,
               ParameterValues* values,
               double* final_cost,
               std::string* ending) {
  CalibrationProblem noisy = problem;
  for (size_t d = 0; d < problem.datasets.size(); ++d) {
    noisy.datasets[d].builder = problem.datasets[d].builder->Resampled(
        DatasetView(problem, static_cast<int>(d), truth), encoder_sigma_rad, rng);
  }
  *values = truth;
  AssemblyOptions one_thread;  // the study shares its threads among the draws
  one_thread.threads = 1;
  const Assembly assembly = Assemble(noisy, set, values, one_thread);
  ceres::Solver::Summary summary;
  ceres::Solve(solver, assembly.problem.get(), &summary);
  *final_cost = summary.final_cost;
  *ending = std::string(ceres::TerminationTypeToString(summary.termination_type)) + " after " +
            std::to_string(summary.iterations.size() - 1) + " iterations";
  return summary.termination_type == ceres::CONVERGENCE;
}

// 95 % bands of each statistic for K converged draws of n parameters.
void SetBands(int K, int n, MonteCarloResult* r) {
  r->ratio_band_lo = 1.0 - 1.96 * std::sqrt(2.0 / (K - 1));
  r->ratio_band_hi = 1.0 + 1.96 * std::sqrt(2.0 / (K - 1));
  r->bias_band = 1.96 / std::sqrt(static_cast<double>(K));
  const double c95 = std::sqrt(0.95 * 0.05 / K) * 1.96;
  r->coverage_band_lo = 0.95 - c95;
  r->coverage_band_hi = 0.95 + c95;
  r->nees_band_lo = ChiSquareQuantile(static_cast<double>(K) * n, 0.025) / K;
  r->nees_band_hi = ChiSquareQuantile(static_cast<double>(K) * n, 0.975) / K;
  r->nees_spread_band_lo = ChiSquareQuantile(static_cast<double>(K - 1) * n, 0.025) / K;
  r->nees_spread_band_hi = ChiSquareQuantile(static_cast<double>(K - 1) * n, 0.975) / K;
}

// Per parameter, the draws' errors against the bound P; needs the bands set.
void AddParameterStats(const IdentificationJacobian& jac,
                       const Eigen::MatrixXd& P,
                       const std::vector<Eigen::VectorXd>& errors,
                       MonteCarloResult* r) {
  const int K = r->converged;
  const int n = static_cast<int>(jac.columns.size());
  for (int j = 0; j < n; ++j) {
    ParameterStats s;
    s.name = jac.columns[j].name;
    s.crlb_std = std::sqrt(P(j, j));
    double mean = 0, var = 0, inside = 0;
    for (const Eigen::VectorXd& e : errors) mean += e[j] / K;
    for (const Eigen::VectorXd& e : errors) {
      var += (e[j] - mean) * (e[j] - mean) / (K - 1);
      inside += std::abs(e[j]) <= 1.96 * s.crlb_std;
    }
    s.sample_std = std::sqrt(var);
    s.variance_ratio = var / P(j, j);
    s.bias_sigma = mean / s.crlb_std;
    s.coverage = inside / K;
    r->ratios_in_band += s.variance_ratio >= r->ratio_band_lo && s.variance_ratio <= r->ratio_band_hi;
    r->parameters.push_back(s);
  }
}

// One draw's solve.
struct Draw {
  bool converged = false;
  ParameterValues values;
  double final_cost = 0;
  std::string ending;  // how the solve ended
};

// Draw k has its own random stream (seeded by the study's seed and k), so
// the results do not depend on how many threads share the draws.
std::vector<Draw> SolveDraws(const CalibrationProblem& problem,
                             const ParameterSet& set,
                             const ParameterValues& truth,
                             const MonteCarloOptions& options,
                             Reporter& reporter) {
  const ceres::Solver::Options solver = ToCeresOptions(problem.solver);
  std::vector<Draw> draws(options.draws);
  std::atomic<int> done{0};
  std::mutex progress;
  ForEachIndex(options.draws, options.threads, [&](int k) {
    std::mt19937_64 rng(options.seed * 1000003ULL + static_cast<uint64_t>(k));
    Draw& d = draws[k];
    d.converged =
        SolveDraw(problem, set, truth, solver, options.encoder_sigma_rad, &rng, &d.values, &d.final_cost, &d.ending);
    const int finished = ++done;
    if (finished % 50 == 0) {
      std::lock_guard<std::mutex> lock(progress);
      reporter.Progress("  " + std::to_string(finished) + "/" + std::to_string(options.draws) + " draws");
    }
  });
  ThrowIfInterrupted("the Monte Carlo study");
  return draws;
}

// The converged draws' errors against the truth over the columns of `jac`,
// with their sums for the study's means.
struct DrawErrors {
  std::vector<Eigen::VectorXd> errors;
  double nees_sum = 0, cost_sum = 0, held_out_sq = 0;
};

// Counts the converged draws and the held-out points into `r`.
DrawErrors ErrorsOf(const CalibrationProblem& problem,
                    const ParameterValues& truth,
                    const IdentificationJacobian& jac,
                    const Eigen::MatrixXd& P_inv,
                    const std::vector<Draw>& draws,
                    MonteCarloResult* r) {
  const int n = static_cast<int>(jac.columns.size());
  const int m = static_cast<int>(jac.J.rows());
  const std::vector<double> t = CoordinateValues(problem.layout, truth, truth);
  DrawErrors out;
  for (const Draw& d : draws) {
    if (!d.converged) continue;
    ++r->converged;
    out.held_out_sq += HeldOutSquaredError(problem, d.values, truth, &r->held_out_points);
    Eigen::VectorXd e(n);
    const std::vector<double> x = CoordinateValues(problem.layout, d.values, truth);
    for (int j = 0; j < n; ++j) e[j] = x[jac.columns[j].index] - t[jac.columns[j].index];
    out.errors.push_back(e);
    out.nees_sum += e.dot(P_inv * e);
    out.cost_sum += 2.0 * d.final_cost / (m - n);
  }
  return out;
}

// The bands assume many converged draws: too few is an error, with the
// first failure as an example.
void RequireConverged(const CalibrationProblem& problem,
                      const MonteCarloOptions& options,
                      const std::vector<Draw>& draws,
                      int K) {
  if (K >= 10) return;
  std::string example;
  for (size_t k = 0; k < draws.size() && example.empty(); ++k) {
    if (!draws[k].converged) example = "draw " + std::to_string(k + 1) + ": " + draws[k].ending;
  }
  throw InputError("monte carlo: only " + std::to_string(K) + " of " + std::to_string(options.draws) +
                   " draws converged (" + example + ", " +
                   TrustRegionNames().Name(problem.solver.trust_region_strategy) +
                   "; each draw starts at the truth: another solver.trust_region_strategy or more "
                   "solver.max_iterations may do)");
}

// The means over the K converged draws: NEES, split into the mean error's
// share (K draws of an unbiased estimator leave about n / K) and the
// scatter about the mean, whitened cost and held-out rms.
void SetMeans(const DrawErrors& e, const Eigen::MatrixXd& P_inv, int n, MonteCarloResult* r) {
  const int K = r->converged;
  r->nees = e.nees_sum / K;
  Eigen::VectorXd mean = Eigen::VectorXd::Zero(n);
  for (const Eigen::VectorXd& error : e.errors) mean += error / K;
  r->nees_bias = mean.dot(P_inv * mean);
  r->nees_spread = r->nees - r->nees_bias;
  r->whitened_cost = e.cost_sum / K;
  if (r->held_out_points > 0) r->held_out_rms_m = std::sqrt(e.held_out_sq / (K * r->held_out_points));
}

// The table's rows, one per parameter.
std::string ParameterRows(const MonteCarloResult& r) {
  std::ostringstream out;
  char buf[1024];
  out << "\n\n| parameter | CRLB std | sample std | var ratio | bias [σ] | coverage ±1.96σ "
         "|\n|---|---|---|---|---|---|\n";
  for (const ParameterStats& s : r.parameters) {
    std::snprintf(buf,
                  sizeof buf,
                  "| %s | %.3e | %.3e | %.3f%s | %+.3f | %.3f |\n",
                  s.name.c_str(),
                  s.crlb_std,
                  s.sample_std,
                  s.variance_ratio,
                  s.variance_ratio < r.ratio_band_lo || s.variance_ratio > r.ratio_band_hi ? " (out)" : "",
                  s.bias_sigma,
                  s.coverage);
    out << buf;
  }
  return out.str();
}

// The statistics over all parameters against their bands.
std::string SummaryLines(const MonteCarloResult& r) {
  double mean_ratio = 0, mean_coverage = 0;
  for (const ParameterStats& s : r.parameters) {
    mean_ratio += s.variance_ratio / r.parameters.size();
    mean_coverage += s.coverage / r.parameters.size();
  }
  char buf[1024];
  std::snprintf(buf,
                sizeof buf,
                "\nvariance ratios: %d of %d inside the band [%.3f, %.3f] (a 95 %% band: about %.1f outside by "
                "chance); mean %.3f\n"
                "bias band ±%.3f σ; mean coverage %.3f (band per parameter [%.3f, %.3f])\n"
                "NEES %.2f, band [%.2f, %.2f] (chi^2 of K*n = %d*%d, divided by K)\n"
                "  = mean error %.2f (about n/K = %.2f without a bias) + scatter about it %.2f, band [%.2f, %.2f]\n"
                "whitened cost 2·cost/(m - n): %.3f (1 expected)\n",
                r.ratios_in_band,
                r.num_parameters,
                r.ratio_band_lo,
                r.ratio_band_hi,
                0.05 * r.num_parameters,
                mean_ratio,
                r.bias_band,
                mean_coverage,
                r.coverage_band_lo,
                r.coverage_band_hi,
                r.nees,
                r.nees_band_lo,
                r.nees_band_hi,
                r.converged,
                r.num_parameters,
                r.nees_bias,
                static_cast<double>(r.num_parameters) / std::max(1, r.converged),
                r.nees_spread,
                r.nees_spread_band_lo,
                r.nees_spread_band_hi,
                r.whitened_cost);
  return buf;
}

}  // namespace

MonteCarloResult RunMonteCarlo(const CalibrationProblem& problem,
                               const MonteCarloOptions& options,
                               Reporter& reporter) {
  const ParameterValues truth = CheckedTruth(problem, options);

  // Dependent values are held at truth; the bound covers the base set.
  const Identifiability id = AnalyzeIdentifiability(
      ComputeIdentificationJacobian(problem, truth, problem.parameters), problem.parameters, problem.analysis);
  const ParameterSet set = FixDependent(problem.parameters, id);
  const IdentificationJacobian jac = ComputeIdentificationJacobian(problem, truth, set);
  const int n = static_cast<int>(jac.columns.size());
  const Eigen::MatrixXd P = (jac.J.transpose() * jac.J).inverse();
  const Eigen::MatrixXd P_inv = jac.J.transpose() * jac.J;

  MonteCarloResult r;
  r.draws = options.draws;
  r.num_parameters = n;
  for (int d : id.dependent) r.fixed.push_back(id.columns[d].name);
  const std::vector<Draw> draws = SolveDraws(problem, set, truth, options, reporter);
  const DrawErrors errors = ErrorsOf(problem, truth, jac, P_inv, draws, &r);
  RequireConverged(problem, options, draws, r.converged);
  SetBands(r.converged, n, &r);
  SetMeans(errors, P_inv, n, &r);
  AddParameterStats(jac, P, errors.errors, &r);
  return r;
}

std::string MonteCarloTable(const MonteCarloResult& r) {
  std::ostringstream out;
  out << "Monte Carlo against the Cramér-Rao bound: " << r.converged << " of " << r.draws << " draws converged, "
      << r.num_parameters << " identifiable parameters";
  if (!r.fixed.empty()) {
    out << " (held at truth:";
    for (const std::string& f : r.fixed) out << " " << f;
    out << ")";
  }
  out << ParameterRows(r) << SummaryLines(r);
  return out.str();
}

}  // namespace calib
