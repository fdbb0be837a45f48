#include "calib/analysis/bias_correction.h"

#include <algorithm>
#include <cmath>
#include <memory>
#include <random>

#include "calib/engine/assembly.h"
#include "calib/engine/concurrent.h"
#include "calib/engine/solve.h"
#include "models/base/errors.h"
#include "models/base/interrupt.h"

namespace calib {
namespace {

// The free coordinates: their names, and their indices among the layout's.
void ListFree(const CalibrationProblem& problem, const ParameterSet& set, BiasEstimate* out) {
  const std::vector<Coordinate> coords = Coordinates(problem.layout);
  for (size_t k = 0; k < coords.size(); ++k) {
    if (!set.free[coords[k].block][coords[k].index]) continue;
    out->parameters.push_back(coords[k].name);
    out->coordinates.push_back(static_cast<int>(k));
  }
}

// Every dataset drawn again about `estimate` from `rng`, solved from
// `values`; false when the solve does not converge.
bool SolveRedrawn(const CalibrationProblem& problem,
                  const ParameterValues& estimate,
                  const ParameterSet& set,
                  const ceres::Solver::Options& solver,
                  std::mt19937_64* rng,
                  ParameterValues* values) {
  CalibrationProblem redrawn = problem;
  for (size_t d = 0; d < problem.datasets.size(); ++d) {
    redrawn.datasets[d].builder = problem.datasets[d].builder->Resampled(
        DatasetView(problem, static_cast<int>(d), estimate), problem.datasets[d].encoder_sigma_rad, rng);
  }
  AssemblyOptions one_thread;
  one_thread.threads = 1;
  const Assembly assembly = Assemble(redrawn, set, values, one_thread);
  ceres::Solver::Summary summary;
  ceres::Solve(solver, assembly.problem.get(), &summary);
  return summary.termination_type == ceres::CONVERGENCE;
}

// The mean shift of the converged draws and its standard error; too few
// converged draws are an error.
void MeanShift(const CalibrationProblem& problem,
               const std::vector<Eigen::VectorXd>& shifts,
               const std::vector<char>& converged,
               BiasEstimate* out) {
  const int draws = static_cast<int>(shifts.size());
  const int n = static_cast<int>(out->coordinates.size());
  out->bias = Eigen::VectorXd::Zero(n);
  Eigen::VectorXd sq = Eigen::VectorXd::Zero(n);
  for (int k = 0; k < draws; ++k) {
    if (!converged[k]) continue;
    ++out->converged;
    out->bias += shifts[k];
    sq += shifts[k].cwiseProduct(shifts[k]);
  }
  if (out->converged * 2 < draws || out->converged < 2) {
    throw InputError(problem.file.string() + ": analysis.bias_correction_draws: only " +
                     std::to_string(out->converged) + " of " + std::to_string(draws) +
                     " redrawn datasets converged (more solver.max_iterations may do)");
  }
  const double K = out->converged;
  out->bias /= K;
  const Eigen::VectorXd variance = (sq / K - out->bias.cwiseProduct(out->bias)) * (K / (K - 1));
  out->standard_error = (variance.cwiseMax(0.0) / K).cwiseSqrt();
}

}  // namespace

BiasEstimate EstimateBias(const CalibrationProblem& problem,
                          const ParameterValues& estimate,
                          const ParameterSet& set,
                          int draws,
                          uint64_t seed,
                          int threads) {
  BiasEstimate out;
  out.draws = draws;
  out.seed = seed;
  ListFree(problem, set, &out);
  const int n = static_cast<int>(out.coordinates.size());
  const std::vector<double> x0 = CoordinateValues(problem.layout, estimate, estimate);
  const ceres::Solver::Options solver = ToCeresOptions(problem.solver);
  std::vector<Eigen::VectorXd> shifts(draws);
  std::vector<char> converged(draws, 0);  // not vector<bool>: threads write neighbouring flags
  ForEachIndex(draws, threads, [&](int k) {
    // Draw k has a stream of its own: the result does not depend on the threads.
    std::mt19937_64 rng(seed * 1000003ULL + static_cast<uint64_t>(k));
    ParameterValues values = estimate;
    if (!SolveRedrawn(problem, estimate, set, solver, &rng, &values)) return;  // counted below
    const std::vector<double> x = CoordinateValues(problem.layout, values, estimate);
    Eigen::VectorXd shift(n);
    for (int j = 0; j < n; ++j) shift[j] = x[out.coordinates[j]] - x0[out.coordinates[j]];
    shifts[k] = shift;
    converged[k] = 1;
  });
  ThrowIfInterrupted("the bias correction");
  MeanShift(problem, shifts, converged, &out);
  return out;
}

ParameterValues CorrectBias(const CalibrationProblem& problem,
                            const ParameterValues& estimate,
                            const BiasEstimate& bias) {
  const std::vector<Coordinate> coords = Coordinates(problem.layout);
  ParameterValues out = estimate;
  std::vector<Eigen::VectorXd> delta(problem.layout.size());
  for (size_t j = 0; j < bias.coordinates.size(); ++j) {
    const Coordinate& c = coords[bias.coordinates[j]];
    if (delta[c.block].size() == 0) delta[c.block] = Eigen::VectorXd::Zero(problem.layout[c.block].TangentSize());
    delta[c.block][c.index] = -bias.bias[j];
  }
  for (int b = 0; b < problem.layout.size(); ++b) {
    if (delta[b].size() == 0) continue;
    if (problem.layout[b].euclidean) {
      for (int i = 0; i < delta[b].size(); ++i) out[b][i] += delta[b][i];
      continue;
    }
    const std::unique_ptr<ceres::Manifold> manifold(problem.layout[b].manifold({}));
    manifold->Plus(estimate[b].data(), delta[b].data(), out[b].data());
  }
  return out;
}

}  // namespace calib
