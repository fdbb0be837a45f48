// Solver settings on the seed-1 problem (300 self-touch samples, 48 free DH
// parameters, examples/seed1/exp1.json): wall time of one full solve per linear
// solver and trust-region strategy, plus one residual + Jacobian evaluation.
// Run: build/bin/solver_bench   (targets: a 300-sample solve well under 1 s)
#include <benchmark/benchmark.h>
#include <ceres/ceres.h>

#include "calib/engine/assembly.h"
#include "calib/engine/job.h"
#include "calib/engine/solve.h"

namespace {

const calib::CalibrationProblem& SeedJob() {
  static const calib::CalibrationProblem job =
      calib::LoadJob(std::string(CALIB_SOURCE_DIR) + "/examples/seed1/exp1.json", calib::SilentReporter());
  return job;
}

void BM_Solve(benchmark::State& state, const char* linear_solver, const char* strategy, int trials) {
  calib::CalibrationProblem job = SeedJob();
  job.solver.linear_solver = *calib::LinearSolverNames().Find(linear_solver);
  job.solver.trust_region_strategy = *calib::TrustRegionNames().Find(strategy);
  if (trials > 1) {
    job.perturbation.fraction = 0.1;
    job.perturbation.trials = trials;
  }
  int iterations = 0;
  double after = 0;
  for (auto _ : state) {
    const calib::RunResult r = calib::Run(job, job.parameters, calib::SilentReporter());
    if (r.best < 0) state.SkipWithError("did not converge");
    iterations = r.trials[r.best].iterations;
    after = r.trials[r.best].after.all.mean_m;
  }
  state.counters["lm_iterations"] = iterations;
  state.counters["after_mean_mm"] = after * 1e3;
}

BENCHMARK_CAPTURE(BM_Solve, dense_qr_lm, "dense_qr", "levenberg_marquardt", 1)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Solve, dense_cholesky_lm, "dense_normal_cholesky", "levenberg_marquardt", 1)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Solve, sparse_cholesky_lm, "sparse_normal_cholesky", "levenberg_marquardt", 1)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Solve, cgnr_lm, "cgnr", "levenberg_marquardt", 1)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Solve, dense_qr_dogleg, "dense_qr", "dogleg", 1)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_Solve, dense_qr_lm_5starts_10pct, "dense_qr", "levenberg_marquardt", 5)
    ->Unit(benchmark::kMillisecond);

// One evaluation of all residuals and the Jacobian at the nominal values.
void BM_EvaluateJacobian(benchmark::State& state) {
  calib::ParameterValues values = SeedJob().initial;
  const calib::Assembly assembly = calib::Assemble(SeedJob(), SeedJob().parameters, &values);
  ceres::Problem& problem = *assembly.problem;
  double cost = 0;
  ceres::CRSMatrix jacobian;
  for (auto _ : state) {
    problem.Evaluate(ceres::Problem::EvaluateOptions(), &cost, nullptr, nullptr, &jacobian);
    benchmark::DoNotOptimize(cost);
  }
  state.counters["rows"] = jacobian.num_rows;
  state.counters["cols"] = jacobian.num_cols;
}
BENCHMARK(BM_EvaluateJacobian)->Unit(benchmark::kMicrosecond);

}  // namespace

BENCHMARK_MAIN();
