#include "calib/engine/solve.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>

#include <ceres/ceres.h>

#include "datasets/io/json_reader.h"
#include "models/base/interrupt.h"

namespace calib {
namespace {

// Per-iteration progress on stderr.
class ProgressPrinter : public ceres::IterationCallback {
 public:
  ProgressPrinter(int trial, int trials) : trial_(trial), trials_(trials) {}
  ceres::CallbackReturnType operator()(const ceres::IterationSummary& s) override {
    std::fprintf(stderr, "  [start %d/%d] iter %3d  cost %.6e  |dcost| %.2e  |grad| %.2e  |step| %.2e  tr %.1e\n",
                 trial_ + 1, trials_, s.iteration, s.cost, s.cost_change, s.gradient_max_norm,
                 s.step_norm, s.trust_region_radius);
    return ceres::SOLVER_CONTINUE;
  }

 private:
  int trial_, trials_;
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

std::string Upper(std::string s) {
  for (char& c : s) c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
  return s;
}

}  // namespace

ceres::Solver::Options ToCeresOptions(const SolverOptions& s) {
  ceres::Solver::Options o;
  CHECK(ceres::StringToLinearSolverType(Upper(s.linear_solver), &o.linear_solver_type));
  CHECK(ceres::StringToTrustRegionStrategyType(Upper(s.trust_region_strategy),
                                               &o.trust_region_strategy_type));
  o.max_num_iterations = s.max_iterations;
  o.function_tolerance = s.function_tolerance;
  o.gradient_tolerance = s.gradient_tolerance;
  o.parameter_tolerance = s.parameter_tolerance;
  o.num_threads = s.num_threads;
  o.logging_type = ceres::SILENT;
  return o;
}

namespace {

void ParameterErrors(const RobotModel& model, const RobotModel& truth, const ParameterSet& set,
                     const PerCoordinate<bool>& observed, Metrics* m) {
  const std::vector<Coordinate> coords = Coordinates(model);
  const std::vector<double> x = CoordinateValues(model, truth), t = CoordinateValues(truth, truth);
  double len = 0, ang = 0;
  int nl = 0, na = 0;
  for (size_t k = 0; k < coords.size(); ++k) {
    const Coordinate& c = coords[k];
    if (!set.free[c.block][c.index] || !observed[c.block][c.index]) continue;
    const double e = x[k] - t[k];  // rotations: the rotation vector of q q_truth^-1 (t = 0)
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

}  // namespace

Calibration::Calibration(const Job& job, bool verbose) : job_(job), verbose_(verbose) {
  for (const DatasetSpec& spec : job_.datasets) {
    if (verbose_) std::fprintf(stderr, "loading dataset '%s' (%s)\n", spec.name.c_str(), spec.path.c_str());
    builders_.push_back(MakeBuilder(spec, job_.nominal));
    if (verbose_) {
      std::fprintf(stderr, "  %d samples, sigma %.4g m\n", builders_.back()->num_samples(),
                   builders_.back()->sigma_m());
    }
  }
}

const RobotModel* Calibration::truth() const {
  for (const auto& b : builders_) {
    if (b->truth()) return b->truth();
  }
  return nullptr;
}

RobotModel Calibration::WithValues(const std::vector<std::vector<double>>& values) const {
  RobotModel model = job_.nominal;
  SetBlockValues(values, &model);
  return model;
}

Metrics Calibration::Evaluate(const RobotModel& model, const ParameterSet& set,
                              const PerCoordinate<bool>& observed) const {
  Metrics m;
  std::vector<double> all, held_out;
  for (const auto& b : builders_) {
    const std::vector<double> e = b->SampleErrors(model);
    all.insert(all.end(), e.begin(), e.end());
    m.per_dataset.push_back(ComputeStats(e));
    const std::vector<double> h = b->HeldOutErrors(model);
    held_out.insert(held_out.end(), h.begin(), h.end());
  }
  m.all = ComputeStats(all);
  m.has_held_out = !held_out.empty();
  m.held_out = ComputeStats(held_out);
  if (truth()) ParameterErrors(model, *truth(), set, observed, &m);
  return m;
}

TrialResult Calibration::RunTrial(int trial, const ParameterSet& set, const PerCoordinate<bool>& observed) const {
  RobotModel model = job_.nominal;
  if (job_.perturbation.fraction > 0) {
    std::mt19937_64 rng(job_.perturbation.seed * 1000003ULL + static_cast<uint64_t>(trial));
    PerturbFree(set, observed, job_.perturbation.fraction, &rng, &model);
  }
  for (int b = 0; b < model.NumBlocks(); ++b) {
    if (model.Block(b).kind == ParameterBlock::kRotation) continue;  // no bounds on rotations
    double* x = model.BlockData(b);
    for (int c = 0; c < model.BlockSize(b); ++c) x[c] = std::clamp(x[c], set.lower[b][c], set.upper[b][c]);
  }
  TrialResult r;
  r.initial = BlockValues(model);
  r.before = Evaluate(model, set, observed);

  ceres::Problem problem;
  for (const auto& b : builders_) b->AddResidualBlocks(&model, &problem);
  set.Apply(&model, &problem);
  ceres::Solver::Options options = ToCeresOptions(job_.solver);
  ProgressPrinter printer(trial, job_.perturbation.trials);
  StopOnSignal stop;
  options.callbacks.push_back(&stop);
  if (verbose_) options.callbacks.push_back(&printer);
  ceres::Solver::Summary summary;
  ceres::Solve(options, &problem, &summary);
  ThrowIfInterrupted("solving (start " + std::to_string(trial + 1) + " of " +
                     std::to_string(job_.perturbation.trials) + ")");

  r.final = BlockValues(model);
  r.after = Evaluate(model, set, observed);
  r.initial_cost = summary.initial_cost;
  r.final_cost = summary.final_cost;
  r.iterations = static_cast<int>(summary.iterations.size()) - 1;
  r.converged = summary.termination_type == ceres::CONVERGENCE;
  r.termination = ceres::TerminationTypeToString(summary.termination_type);
  r.message = summary.message;
  r.time_s = summary.total_time_in_seconds;
  if (verbose_) {
    std::fprintf(stderr, "  [start %d/%d] %s after %d iterations (%.3f s): %s\n", trial + 1,
                 job_.perturbation.trials, r.termination.c_str(), r.iterations, r.time_s,
                 r.message.c_str());
  }
  return r;
}

RunResult Calibration::Observe() const {
  // Which blocks the residuals read: build the problem once on a scratch copy.
  RunResult result;
  RobotModel scratch = job_.nominal;
  ceres::Problem problem;
  for (const auto& b : builders_) b->AddResidualBlocks(&scratch, &problem);
  result.num_residuals = problem.NumResiduals();
  for (int b = 0; b < scratch.NumBlocks(); ++b) {
    result.observed.emplace_back(scratch.TangentSize(b), problem.HasParameterBlock(scratch.BlockData(b)));
  }
  return result;
}

void Calibration::RequireEnoughResiduals(const ParameterSet& set) const {
  const RunResult seen = Observe();
  int num_free = 0, num_priors = 0;
  for (const Coordinate& c : Coordinates(job_.nominal)) {
    if (!set.free[c.block][c.index] || !seen.observed[c.block][c.index]) continue;
    ++num_free;
    num_priors += !c.rotation && set.prior[c.block][c.index].active;
  }
  if (seen.num_residuals + num_priors < num_free) {
    throw InputError(job_.file.string() + ": the datasets give " + std::to_string(seen.num_residuals) +
                     " residuals" + (num_priors ? " and the priors " + std::to_string(num_priors) : std::string()) +
                     " for " + std::to_string(num_free) +
                     " free parameters: a least-squares fit needs at least as many residuals as unknowns (add "
                     "samples or free fewer parameters)");
  }
}

RunResult Calibration::Run(const ParameterSet& set) const {
  RequireEnoughResiduals(set);
  RunResult result = Observe();
  std::vector<std::string> unobserved;
  for (const Coordinate& c : Coordinates(job_.nominal)) {
    if (set.free[c.block][c.index] && !result.observed[c.block][c.index]) unobserved.push_back(c.name);
  }
  if (!unobserved.empty()) {
    std::fprintf(stderr, "warning: %zu free parameters are read by no dataset and keep their nominal values:",
                 unobserved.size());
    for (const std::string& n : unobserved) std::fprintf(stderr, " %s", n.c_str());
    std::fprintf(stderr, "\n");
  }
  for (int t = 0; t < job_.perturbation.trials; ++t) {
    result.trials.push_back(RunTrial(t, set, result.observed));
    const TrialResult& r = result.trials.back();
    if (r.converged && (result.best < 0 || r.final_cost < result.trials[result.best].final_cost)) {
      result.best = t;
    }
  }
  return result;
}

}  // namespace calib
