#include "calib/analysis/validation.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <random>

#include "calib/analysis/analysis.h"
#include "calib/engine/solve.h"
#include "models/base/errors.h"

namespace calib {
namespace {

// Per dataset, the fold of each sample: a seeded shuffle dealt round-robin
// (cross-validation), or the first share of it marked 0 (split; the rest -1).
std::vector<std::vector<int>> AssignFolds(const CalibrationProblem& p, const ValidationOptions& o) {
  std::vector<std::vector<int>> fold(p.datasets.size());
  for (size_t d = 0; d < p.datasets.size(); ++d) {
    const int n = p.datasets[d].builder->num_samples();
    std::vector<int> order(n);
    for (int i = 0; i < n; ++i) order[i] = i;
    std::mt19937_64 rng(o.seed * 1000003ULL + d);
    std::shuffle(order.begin(), order.end(), rng);
    fold[d].assign(n, -1);
    if (o.method == ValidationMethod::kSplit) {
      const int held = std::min(n - 1, std::max(1, static_cast<int>(std::lround(o.fraction * n))));
      for (int k = 0; k < held; ++k) fold[d][order[k]] = 0;
    } else {
      for (int k = 0; k < n; ++k) fold[d][order[k]] = k % o.folds;
    }
  }
  return fold;
}

// The problem with each dataset's samples where `keep(d, i)`.
template <typename Keep>
CalibrationProblem WithSamples(const CalibrationProblem& p, Keep keep, std::vector<std::vector<int>>* kept) {
  CalibrationProblem out = p;
  kept->assign(p.datasets.size(), {});
  for (size_t d = 0; d < p.datasets.size(); ++d) {
    for (int i = 0; i < p.datasets[d].builder->num_samples(); ++i) {
      if (keep(d, i)) (*kept)[d].push_back(i);
    }
    out.datasets[d].builder = p.datasets[d].builder->Subset((*kept)[d]);
    out.datasets[d].write_subset = nullptr;
  }
  return out;
}

// Sums over held-out samples, per dataset.
struct Sums {
  int samples = 0, predicted = 0, own_refitted = 0;
  double sq = 0, abs = 0, predicted_sq = 0;
};

// The held-out samples of `fold`, the robot and every value a refit saw held
// at the refit's; own values (a contact, a plane) that no refit sample read
// are fitted on the held-out samples (their number per dataset into
// `refitted_of`).
CalibrationProblem HeldOutProblem(const CalibrationProblem& p,
                                  const CalibrationProblem& train,
                                  const std::vector<std::vector<int>>& folds,
                                  int fold,
                                  const ParameterValues& fitted,
                                  std::vector<int>* refitted_of) {
  std::vector<std::vector<int>> test_idx;
  CalibrationProblem test = WithSamples(
      p, [&](size_t d, int i) { return folds[d][i] == fold; }, &test_idx);
  test.initial = fitted;
  test.perturbation = Perturbation();
  const PerCoordinate<bool> seen = Observe(train).observed;
  ParameterSet own_set(test.layout);
  refitted_of->assign(p.datasets.size(), 0);
  for (size_t d = 0; d < p.datasets.size(); ++d) {
    const int n = static_cast<int>(p.datasets[d].builder->OwnBlocks().size());
    for (int k = 0; k < n; ++k) {
      const int b = p.own_first[d] + k;
      for (size_t c = 0; c < own_set.free[b].size(); ++c) {
        own_set.free[b][c] = p.parameters.free[b][c] && !seen[b][c];
        (*refitted_of)[d] += own_set.free[b][c];
      }
    }
  }
  test.parameters = own_set;
  return test;
}

// The held-out samples' Jacobian at the refit's values over the values its
// covariance is of; false without a covariance or when the held-out samples
// read none of them.
bool HeldOutJacobian(const CalibrationProblem& p,
                     const AnalyzedRun& run,
                     const CalibrationProblem& test,
                     const ParameterValues& fitted,
                     IdentificationJacobian* jac) {
  ParameterSet cov_set = run.solved_set;
  if (run.auto_fixed.empty()) cov_set = FixDependent(p.parameters, run.at_solution.identifiability);
  if (!run.at_solution.covariance.ok) return false;
  try {
    *jac = ComputeIdentificationJacobian(test, fitted, cov_set);
  } catch (const InputError&) {
    return false;  // nothing free read by the held-out samples
  }
  return true;
}

// The covariance's row of each column of `jac` (-1: not in it).
std::vector<int> CovarianceRows(const IdentificationJacobian& jac, const CovarianceReport& cov) {
  std::map<std::string, int> cov_index;
  for (size_t k = 0; k < cov.parameters.size(); ++k) cov_index[cov.parameters[k]] = static_cast<int>(k);
  std::vector<int> col_to_cov;
  for (const FreeColumn& c : jac.columns) {
    auto it = cov_index.find(c.name);
    col_to_cov.push_back(it == cov_index.end() ? -1 : it->second);
  }
  return col_to_cov;
}

// A sample's rows in the covariance's columns into `R` (`n` of them); false
// when the sample has a derivative the covariance does not cover.
bool InCovarianceColumns(const Eigen::MatrixXd& rows, const std::vector<int>& col_to_cov, int n, Eigen::MatrixXd* R) {
  *R = Eigen::MatrixXd::Zero(rows.rows(), n);
  for (int c = 0; c < rows.cols(); ++c) {
    if (rows.col(c).cwiseAbs().maxCoeff() == 0) continue;
    if (col_to_cov[c] < 0) return false;
    R->col(col_to_cov[c]) = rows.col(c);
  }
  return true;
}

// The covariance's prediction of the held-out samples' squared error (the
// noise and the refit's uncertainty), per dataset, for samples whose every
// derivative the refit's covariance covers.
void AddPredictions(const CalibrationProblem& p,
                    const AnalyzedRun& run,
                    const CalibrationProblem& test,
                    const ParameterValues& fitted,
                    std::vector<Sums>* sums) {
  const CovarianceReport& cov = run.at_solution.covariance;
  const double noise_factor = cov.scaled ? cov.variance_factor : 1.0;
  IdentificationJacobian jac;
  const bool have_jac = HeldOutJacobian(p, run, test, fitted, &jac);
  const std::vector<int> col_to_cov = CovarianceRows(jac, cov);
  std::vector<int> dataset_of_sample;
  for (size_t d = 0; d < test.datasets.size(); ++d) {
    dataset_of_sample.insert(dataset_of_sample.end(), test.datasets[d].builder->num_samples(), static_cast<int>(d));
  }
  const int m = have_jac ? static_cast<int>(jac.J.rows()) : 0;
  for (int r0 = 0; r0 < m;) {
    int r1 = r0;
    const int sample = jac.sample_of_row[r0];
    while (r1 < m && jac.sample_of_row[r1] == sample) ++r1;
    const Eigen::MatrixXd rows = jac.J.middleRows(r0, r1 - r0);
    r0 = r1;
    Eigen::MatrixXd R;
    if (!InCovarianceColumns(rows, col_to_cov, static_cast<int>(cov.covariance.rows()), &R)) continue;
    const Eigen::MatrixXd& S = jac.sample_to_metres[sample];
    const Eigen::MatrixXd Jm = S * R;
    Sums& s = (*sums)[dataset_of_sample[sample]];
    s.predicted_sq += noise_factor * (S * S.transpose()).trace() + (Jm * cov.covariance * Jm.transpose()).trace();
    ++s.predicted;
  }
}

// One refit without the samples of `fold`, scored on them.
void RunFold(const CalibrationProblem& p,
             const std::vector<std::vector<int>>& folds,
             int fold,
             std::vector<Sums>* sums) {
  std::vector<std::vector<int>> train_idx;
  const CalibrationProblem train = WithSamples(
      p, [&](size_t d, int i) { return folds[d][i] != fold; }, &train_idx);
  const AnalyzedRun run = RunAndAnalyze(train, SilentReporter(), false);
  if (run.run.best < 0) {
    throw InputError(WhereOf(p) + ": validation: the refit without fold " + std::to_string(fold + 1) +
                     " did not converge: " + run.run.trials[0].message);
  }
  const ParameterValues& fitted = run.run.trials[run.run.best].final;
  std::vector<int> refitted_of;
  const CalibrationProblem test = HeldOutProblem(p, train, folds, fold, fitted, &refitted_of);
  const ModelEvaluation e = EvaluateModel(test, SilentReporter());
  AddPredictions(p, run, test, fitted, sums);
  for (const SampleResidual& r : e.residuals) {
    Sums& s = (*sums)[r.dataset];
    ++s.samples;
    s.sq += r.after_m * r.after_m;
    s.abs += r.after_m;
  }
  for (size_t d = 0; d < p.datasets.size(); ++d) (*sums)[d].own_refitted += refitted_of[d];
}

HeldOutStats Stats(const std::string& name, const Sums& s) {
  HeldOutStats h;
  h.dataset = name;
  h.samples = s.samples;
  if (s.samples > 0) {
    h.rms_m = std::sqrt(s.sq / s.samples);
    h.mean_m = s.abs / s.samples;
  }
  h.predicted_samples = s.predicted;
  if (s.predicted > 0) h.predicted_rms_m = std::sqrt(s.predicted_sq / s.predicted);
  h.own_refitted = s.own_refitted;
  return h;
}

}  // namespace

ValidationResult Validate(const CalibrationProblem& p, const ValidationOptions& o, Reporter& reporter) {
  ValidationResult out;
  out.options = o;
  if (!o.enabled()) return out;
  for (const Dataset& d : p.datasets) {
    const int need = o.method == ValidationMethod::kSplit ? 2 : o.folds;
    if (d.builder->num_samples() < need) {
      throw InputError(WhereOf(p) + ": " + ValidationMethodNames().Name(o.method) + ": dataset '" + d.spec.name + "' has " +
                       std::to_string(d.builder->num_samples()) + " samples, fewer than the " + std::to_string(need) +
                       " it needs");
    }
  }
  const std::vector<std::vector<int>> folds = AssignFolds(p, o);
  const int fits = o.method == ValidationMethod::kSplit ? 1 : o.folds;
  std::vector<Sums> sums(p.datasets.size());
  for (int f = 0; f < fits; ++f) {
    reporter.Progress(ValidationMethodNames().Name(o.method) + std::string(": refit ") + std::to_string(f + 1) + "/" + std::to_string(fits) +
                      " without its held-out samples");
    RunFold(p, folds, f, &sums);
  }
  out.fits = fits;
  Sums all;
  for (size_t d = 0; d < p.datasets.size(); ++d) {
    out.datasets.push_back(Stats(p.datasets[d].spec.name, sums[d]));
    all.samples += sums[d].samples;
    all.predicted += sums[d].predicted;
    all.own_refitted += sums[d].own_refitted;
    all.sq += sums[d].sq;
    all.abs += sums[d].abs;
    all.predicted_sq += sums[d].predicted_sq;
  }
  out.all = Stats("all", all);
  return out;
}

}  // namespace calib
