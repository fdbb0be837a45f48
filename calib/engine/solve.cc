#include "calib/engine/solve.h"

#include <ceres/ceres.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdarg>
#include <cstdio>

#include "calib/engine/assembly.h"
#include "models/base/errors.h"
#include "models/base/interrupt.h"

namespace calib {
namespace {

// Per-iteration progress.
class ProgressPrinter : public ceres::IterationCallback {
 public:
  ProgressPrinter(int trial, int trials, Reporter& reporter) : trial_(trial), trials_(trials), reporter_(reporter) {}
  ceres::CallbackReturnType operator()(const ceres::IterationSummary& s) override {
    char line[200];
    std::snprintf(line,
                  sizeof line,
                  "  [start %d/%d] iter %3d  cost %.6e  |dcost| %.2e  |grad| %.2e  |step| %.2e  tr %.1e",
                  trial_ + 1,
                  trials_,
                  s.iteration,
                  s.cost,
                  s.cost_change,
                  s.gradient_max_norm,
                  s.step_norm,
                  s.trust_region_radius);
    reporter_.Progress(line);
    return ceres::SOLVER_CONTINUE;
  }

 private:
  int trial_, trials_;
  Reporter& reporter_;
};

// Stops the solve when SIGINT, SIGTERM or SIGHUP is pending (Ceres then ends
// with USER_FAILURE and the caller throws Interrupted).
class StopOnSignal : public ceres::IterationCallback {
 public:
  ceres::CallbackReturnType operator()(const ceres::IterationSummary&) override {
    TestHoldPoint("solve");
    return PendingSignal() != 0 ? ceres::SOLVER_ABORT : ceres::SOLVER_CONTINUE;
  }
};

void ParameterErrors(const CalibrationProblem& p,
                     const ParameterValues& values,
                     const ParameterValues& truth,
                     const ParameterSet& set,
                     const PerCoordinate<bool>& observed,
                     Metrics* m) {
  const std::vector<Coordinate> coords = Coordinates(p.layout);
  // Rotations as the rotation vector of q q_truth^-1 (the truth itself is 0).
  const std::vector<double> x = CoordinateValues(p.layout, values, truth), t = CoordinateValues(p.layout, truth, truth);
  double len = 0, ang = 0;
  int nl = 0, na = 0;
  for (size_t k = 0; k < coords.size(); ++k) {
    const Coordinate& c = coords[k];
    if (!set.free[c.block][c.index] || !observed[c.block][c.index]) continue;
    const double e = x[k] - t[k];
    if (c.length) {
      len += e * e;
      ++nl;
    } else {
      ang += e * e;
      ++na;
    }
  }
  m->has_truth = true;
  m->length_error_rms_m = nl ? std::sqrt(len / nl) : 0;
  m->angle_error_rms_rad = na ? std::sqrt(ang / na) : 0;
}

// Distances between what `values` and the dataset's truth predict at its
// held-out configurations.
std::vector<double> HeldOutErrors(const CalibrationProblem& p, int d, const ParameterValues& values) {
  const Dataset& ds = p.datasets[d];
  if (!ds.truth || ds.held_out.empty()) return {};
  ParameterValues truth = ds.truth->Values();
  for (int b = p.layout.num_model_blocks(); b < p.layout.size(); ++b) truth.push_back(values[b]);
  const std::vector<Eigen::Vector3d> a = ds.builder->PredictPoints(DatasetView(p, d, values), ds.held_out);
  const std::vector<Eigen::Vector3d> t = ds.builder->PredictPoints(DatasetView(p, d, truth), ds.held_out);
  std::vector<double> errors;
  for (size_t i = 0; i < a.size() && i < t.size(); ++i) errors.push_back((a[i] - t[i]).norm());
  return errors;
}

TrialResult RunTrial(const CalibrationProblem& p,
                     int trial,
                     const ParameterSet& set,
                     const PerCoordinate<bool>& observed,
                     Reporter& reporter) {
  ParameterValues values = StartValues(p, set, observed, trial);
  TrialResult r;
  r.initial = values;
  r.before = Evaluate(p, values, set, observed);

  Assembly assembly = Assemble(p, set, &values);
  ceres::Solver::Options options = ToCeresOptions(p.solver);
  ProgressPrinter printer(trial, p.perturbation.trials, reporter);
  StopOnSignal stop;
  options.callbacks.push_back(&stop);
  options.callbacks.push_back(&printer);
  ceres::Solver::Summary summary;
  ceres::Solve(options, assembly.problem.get(), &summary);
  ThrowIfInterrupted("solving (start " + std::to_string(trial + 1) + " of " + std::to_string(p.perturbation.trials) +
                     ")");

  r.final = values;
  r.after = Evaluate(p, values, set, observed);
  static_cast<SolveOutcome&>(r) = Outcome(summary);
  r.time_s = summary.total_time_in_seconds;
  const int dof = summary.num_residuals_reduced - summary.num_effective_parameters_reduced;
  r.variance_factor = dof > 0 ? 2 * summary.final_cost / dof : 0;
  bool stated = true;
  for (const Dataset& d : p.datasets) stated = stated && d.builder->noise_stated();
  r.diagnosis = DiagnoseTrial(p.solver, summary, stated, r.variance_factor);
  char line[300];
  std::snprintf(line,
                sizeof line,
                "  [start %d/%d] %s after %d iterations (%.3f s): %s",
                trial + 1,
                p.perturbation.trials,
                r.termination.c_str(),
                r.iterations,
                r.time_s,
                r.message.c_str());
  reporter.Progress(line);
  if (!r.diagnosis.empty()) reporter.Warning("  [start " + std::to_string(trial + 1) + "] " + r.diagnosis);
  return r;
}

// Relative fall of the cost over the last `n` iterations of the summary.
double RecentFall(const ceres::Solver::Summary& s, int n) {
  const int last = static_cast<int>(s.iterations.size()) - 1;
  if (last < 1) return 0;
  const double now = s.iterations[last].cost, then = s.iterations[std::max(0, last - n)].cost;
  return now > 0 ? (then - now) / now : 0;
}

// A diagnosis' sentence through a printf format (cut at 899 characters).
__attribute__((format(printf, 1, 2))) std::string Sentence(const char* format, ...) {
  char text[900];
  va_list args;
  va_start(args, format);
  std::vsnprintf(text, sizeof text, format, args);
  va_end(args);
  return text;
}

// Each diagnosis' sentence; `lm`: the trust region is Levenberg-Marquardt
// (the other strategy is then the one to suggest).
std::string CouldNotGoOn(const ceres::Solver::Summary& summary) {
  return Sentence(
      "the solver could not go on (%s): a residual or Jacobian was not finite or the linear "
      "solver failed; check the data for NaN or outliers of metres, and the initial values "
      "(a configuration at a singularity, a frame far off)",
      summary.message.c_str());
}

std::string StoppedAtMaxIterations(const SolverOptions& solver, const ceres::Solver::Summary& summary, bool lm) {
  const double fall = RecentFall(summary, 10);
  if (fall > 1e-6) {
    return Sentence(
        "stopped at solver.max_iterations = %d with the cost still falling (%.2g %% over the last "
        "10 iterations): raise solver.max_iterations (e.g. to %d)%s; `calib bench JOB --out DIR` "
        "times both",
        solver.max_iterations,
        100 * fall,
        4 * solver.max_iterations,
        lm ? " or try solver.trust_region_strategy \"dogleg\", which can take fewer iterations "
             "along narrow valleys (a registration, a tool offset nearly aligned with it)"
           : " or try solver.trust_region_strategy \"levenberg_marquardt\"");
  }
  return Sentence(
      "stopped at solver.max_iterations = %d with the cost no longer falling: the free "
      "parameters are probably not identifiable (see identifiability.auto_fix), or the "
      "tolerances are tighter than the data allow (solver.function_tolerance %.1g)",
      solver.max_iterations,
      solver.function_tolerance);
}

std::string ResidualsAboveNoise(double variance_factor, bool lm) {
  return Sentence(
      "converged, but the residuals are %.1fx the stated noise (variance factor %.3g): a local "
      "minimum from a start far off (a sensor's registration at the identity: try "
      "solver.trust_region_strategy \"%s\", give a closer initial pose, or several starts with "
      "perturbation.trials), a stated noise too small, or a model misfit (unmodelled effects: "
      "compliance, backlash)",
      std::sqrt(variance_factor),
      variance_factor,
      lm ? "dogleg" : "levenberg_marquardt");
}

std::string ResidualsBelowNoise(double variance_factor, int dof) {
  return Sentence(
      "converged with residuals below the stated noise (variance factor %.3g, expected 1 +- %.2f): "
      "the free parameters fit part of the noise, so weakly identifiable directions drift (see "
      "identifiability: weakly identifiable); add data that constrain them, priors, or fix them, "
      "or check that the stated noise is not too large",
      variance_factor,
      std::sqrt(2.0 / dof));
}

}  // namespace

std::string DiagnoseTrial(const SolverOptions& solver,
                          const ceres::Solver::Summary& summary,
                          bool noise_stated,
                          double variance_factor) {
  const int iterations = static_cast<int>(summary.iterations.size()) - 1;
  const bool lm = solver.trust_region_strategy == TrustRegion::kLevenbergMarquardt;
  if (summary.termination_type == ceres::FAILURE || summary.termination_type == ceres::USER_FAILURE) {
    return CouldNotGoOn(summary);
  }
  if (summary.termination_type == ceres::NO_CONVERGENCE && iterations >= solver.max_iterations) {
    return StoppedAtMaxIterations(solver, summary, lm);
  }
  if (summary.termination_type == ceres::NO_CONVERGENCE) {
    return "stopped before converging: " + summary.message;
  }
  if (noise_stated && variance_factor > kSuspectVarianceFactor) return ResidualsAboveNoise(variance_factor, lm);
  const int dof = summary.num_residuals_reduced - summary.num_effective_parameters_reduced;
  if (noise_stated && dof >= 50 && variance_factor < kOverfitVarianceFactor) {
    return ResidualsBelowNoise(variance_factor, dof);
  }
  return "";
}

SolveOutcome Outcome(const ceres::Solver::Summary& summary) {
  SolveOutcome s;
  s.initial_cost = summary.initial_cost;
  s.final_cost = summary.final_cost;
  s.iterations = static_cast<int>(summary.iterations.size()) - 1;
  s.termination = ceres::TerminationTypeToString(summary.termination_type);
  s.message = summary.message;
  s.converged = summary.termination_type == ceres::CONVERGENCE;
  return s;
}

nlohmann::json OutcomeJson(const SolveOutcome& s) {
  return {{"initial_cost", s.initial_cost},
          {"final_cost", s.final_cost},
          {"iterations", s.iterations},
          {"termination", s.termination}};
}

SolveSummary Summarize(const ceres::Solver::Summary& summary) {
  SolveSummary s;
  static_cast<SolveOutcome&>(s) = Outcome(summary);
  s.preprocessor_s = summary.preprocessor_time_in_seconds;
  s.residual_s = summary.residual_evaluation_time_in_seconds;
  s.jacobian_s = summary.jacobian_evaluation_time_in_seconds;
  s.linear_solver_s = summary.linear_solver_time_in_seconds;
  s.jacobian_evaluations = summary.num_jacobian_evaluations;
  return s;
}

nlohmann::json StepsJson(const SolveSummary& s) {
  nlohmann::json j = OutcomeJson(s);
  j.update({{"linear_solver_s", s.linear_solver_s}, {"jacobian_evaluations", s.jacobian_evaluations}});
  return j;
}

ParameterValues StartValues(const CalibrationProblem& p,
                            const ParameterSet& set,
                            const PerCoordinate<bool>& observed,
                            int trial) {
  ParameterValues values = p.initial;
  if (p.perturbation.fraction > 0) {
    std::mt19937_64 rng(p.perturbation.seed * 1000003ULL + static_cast<uint64_t>(trial));
    PerturbFree(p.layout, set, observed, p.perturbation.fraction, &rng, &values);
  }
  for (int b = 0; b < p.layout.size(); ++b) {
    if (!p.layout[b].euclidean) continue;  // no bounds on rotations and directions
    for (size_t c = 0; c < values[b].size(); ++c) {
      values[b][c] = std::clamp(values[b][c], set.lower[b][c], set.upper[b][c]);
    }
  }
  return values;
}

ceres::Solver::Options ToCeresOptions(const SolverOptions& s) {
  ceres::Solver::Options o;
  switch (s.linear_solver) {
    case LinearSolver::kDenseQr: o.linear_solver_type = ceres::DENSE_QR; break;
    case LinearSolver::kDenseNormalCholesky: o.linear_solver_type = ceres::DENSE_NORMAL_CHOLESKY; break;
    case LinearSolver::kSparseNormalCholesky: o.linear_solver_type = ceres::SPARSE_NORMAL_CHOLESKY; break;
    case LinearSolver::kDenseSchur: o.linear_solver_type = ceres::DENSE_SCHUR; break;
    case LinearSolver::kSparseSchur: o.linear_solver_type = ceres::SPARSE_SCHUR; break;
    case LinearSolver::kIterativeSchur: o.linear_solver_type = ceres::ITERATIVE_SCHUR; break;
    case LinearSolver::kCgnr: o.linear_solver_type = ceres::CGNR; break;
  }
  o.trust_region_strategy_type =
      s.trust_region_strategy == TrustRegion::kLevenbergMarquardt ? ceres::LEVENBERG_MARQUARDT : ceres::DOGLEG;
  o.dogleg_type =
      s.trust_region_strategy == TrustRegion::kDoglegSubspace ? ceres::SUBSPACE_DOGLEG : ceres::TRADITIONAL_DOGLEG;
  o.max_num_iterations = s.max_iterations;
  o.function_tolerance = s.function_tolerance;
  o.gradient_tolerance = s.gradient_tolerance;
  o.parameter_tolerance = s.parameter_tolerance;
  // Ceres evaluates single-threaded: the assembly's own parallel evaluation
  // uses s.num_threads with results that do not depend on the thread count
  // (calib/engine/parallel_evaluation.h); Ceres' threads would change the
  // cost's last bits from run to run, and its Schur elimination's sums too.
  o.num_threads = 1;
  o.logging_type = ceres::SILENT;
  return o;
}

std::vector<SampleResidual> PerSampleResiduals(const CalibrationProblem& p,
                                               const ParameterValues& before,
                                               const ParameterValues& after) {
  std::vector<SampleResidual> out;
  for (size_t d = 0; d < p.datasets.size(); ++d) {
    const ProblemBuilder& b = *p.datasets[d].builder;
    const std::vector<double> e0 = b.SampleErrors(DatasetView(p, static_cast<int>(d), before));
    const std::vector<double> e1 = b.SampleErrors(DatasetView(p, static_cast<int>(d), after));
    for (size_t i = 0; i < e0.size(); ++i)
      out.push_back({static_cast<int>(d), static_cast<int>(i), e0[i], e1[i], 0, 0});
  }
  // Whitened residuals of the measurement blocks (no loss), in the same order.
  ParameterValues values = after;
  const Assembly a = Assemble(p, p.parameters, &values, AssemblyOptions::DataAlone());
  for (size_t k = 0; k < a.measurements.size() && k < out.size(); ++k) {
    const ceres::CostFunction* cost = a.problem->GetCostFunctionForResidualBlock(a.measurements[k]);
    std::vector<double*> blocks;
    a.problem->GetParameterBlocksForResidualBlock(a.measurements[k], &blocks);
    const int rows = cost->num_residuals();
    Eigen::VectorXd r(rows);
    const int nk = a.nuisance_of[k] ? a.nuisance_size[k] : 0;
    if (nk > 0) {
      // Per-sample unknowns (the last block): the residual their best values
      // leave, to first order, P r with N projected out.
      std::vector<double*> jac(blocks.size(), nullptr);
      Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> N(rows, nk);
      jac.back() = N.data();
      cost->Evaluate(blocks.data(), r.data(), jac.data());
      r = EliminationProjector(N) * r;
    } else {
      cost->Evaluate(blocks.data(), r.data(), nullptr);
    }
    out[k].whitened = r.norm();
    out[k].dimension = static_cast<int>(r.size());
  }
  return out;
}

ModelEvaluation EvaluateModel(const CalibrationProblem& p, Reporter& reporter) {
  ModelEvaluation e;
  const RunResult observed = Observe(p);
  ParameterValues values = p.initial;
  e.own_fitted = p.parameters.NumFree();
  if (e.own_fitted > 0) {
    reporter.Progress("fitting the datasets' own unknowns (" + std::to_string(e.own_fitted) +
                      " values), the robot held");
    const RunResult r = Run(p, p.parameters, reporter);
    if (r.best < 0) {
      throw InputError(WhereOf(p) +
                       ": the datasets' own unknowns did not converge with the model held: " + r.trials[0].message);
    }
    values = r.trials[r.best].final;
  }
  e.metrics = Evaluate(p, values, p.parameters, observed.observed);
  e.residuals = PerSampleResiduals(p, p.initial, values);
  double chi2 = 0;
  int m = 0;
  for (const SampleResidual& s : e.residuals) {
    chi2 += s.whitened * s.whitened;
    m += s.dimension;
  }
  e.variance_factor = m > e.own_fitted ? chi2 / (m - e.own_fitted) : 0;
  for (const Dataset& d : p.datasets) e.noise_stated = e.noise_stated && d.builder->noise_stated();
  return e;
}

std::vector<double> AllSampleErrors(const CalibrationProblem& p, const ParameterValues& values) {
  std::vector<double> all;
  for (size_t d = 0; d < p.datasets.size(); ++d) {
    const std::vector<double> e = p.datasets[d].builder->SampleErrors(DatasetView(p, static_cast<int>(d), values));
    all.insert(all.end(), e.begin(), e.end());
  }
  return all;
}

Metrics Evaluate(const CalibrationProblem& p,
                 const ParameterValues& values,
                 const ParameterSet& set,
                 const PerCoordinate<bool>& observed) {
  Metrics m;
  std::vector<double> all, held_out;
  for (size_t d = 0; d < p.datasets.size(); ++d) {
    const std::vector<double> e = p.datasets[d].builder->SampleErrors(DatasetView(p, static_cast<int>(d), values));
    all.insert(all.end(), e.begin(), e.end());
    m.per_dataset.push_back(ComputeStats(e));
    const std::vector<double> h = HeldOutErrors(p, static_cast<int>(d), values);
    held_out.insert(held_out.end(), h.begin(), h.end());
  }
  m.all = ComputeStats(all);
  m.has_held_out = !held_out.empty();
  m.held_out = ComputeStats(held_out);
  if (const std::optional<ParameterValues> truth = TruthValues(p))
    ParameterErrors(p, values, *truth, set, observed, &m);
  return m;
}

RunResult Observe(const CalibrationProblem& p) {
  RunResult result;
  ParameterValues scratch = p.initial;
  const Assembly a = Assemble(p, ParameterSet(p.layout), &scratch, AssemblyOptions::DataAlone());
  result.num_residuals = a.problem->NumResiduals();
  result.observed = a.observed;
  return result;
}

void RequireEnoughResiduals(const CalibrationProblem& p, const ParameterSet& set) {
  const RunResult seen = Observe(p);
  int num_free = 0, num_priors = 0;
  for (const Coordinate& c : Coordinates(p.layout)) {
    if (!set.free[c.block][c.index] || !seen.observed[c.block][c.index]) continue;
    ++num_free;
    num_priors += !c.on_manifold && set.prior[c.block][c.index].active;
  }
  if (num_free == 0) {
    throw InputError(WhereOf(p) +
                     ": no free parameter is read by any dataset (the free values lie off every "
                     "measured path): nothing to calibrate");
  }
  if (seen.num_residuals + num_priors < num_free) {
    throw InputError(WhereOf(p) + ": the datasets give " + std::to_string(seen.num_residuals) + " residuals" +
                     (num_priors ? " and the priors " + std::to_string(num_priors) : std::string()) + " for " +
                     std::to_string(num_free) +
                     " free parameters: a least-squares fit needs at least as many residuals as unknowns (add "
                     "samples or free fewer parameters)");
  }
}

RunResult Run(const CalibrationProblem& p, const ParameterSet& set, Reporter& reporter) {
  RequireEnoughResiduals(p, set);
  RunResult result = Observe(p);
  std::string unobserved;
  int num_unobserved = 0;
  for (const Coordinate& c : Coordinates(p.layout)) {
    if (set.free[c.block][c.index] && !result.observed[c.block][c.index]) {
      unobserved += " " + c.name;
      ++num_unobserved;
    }
  }
  if (num_unobserved > 0) {
    reporter.Warning("warning: " + std::to_string(num_unobserved) +
                     " free parameters are read by no dataset and keep their nominal values:" + unobserved);
  }
  for (int t = 0; t < p.perturbation.trials; ++t) {
    result.trials.push_back(RunTrial(p, t, set, result.observed, reporter));
    const TrialResult& r = result.trials.back();
    if (r.converged && (result.best < 0 || r.final_cost < result.trials[result.best].final_cost)) result.best = t;
  }
  return result;
}

}  // namespace calib
