// The Jacobian floor comparison: one residual + Jacobian evaluation per
// sample of a point-path dataset, timed in one run, interleaved: the
// hand-derived analytic DH Jacobian (the floor, bench/analytic_dh.h), the
// engine's chain-rule cost (PathMeasurementCost), autodiff of the whole chain
// (DynamicAutoDiffCostFunction, the engine before) and central numeric
// differences.
#pragma once

#include <string>
#include <vector>

#include "calib/engine/calibration_problem.h"
#include "calib/engine/solve.h"

namespace calib::bench {

struct FloorRow {
  std::string method;
  double per_sample_s = 0;  // median over the passes
  double ratio_to_floor = 0;
};

struct FloorResult {
  int samples = 0, path_blocks = 0, passes = 0;
  std::vector<FloorRow> rows;  // rows[0]: the floor
};

// The first dataset must be a point-path kind (skin_touch, position); throws
// InputError otherwise.
FloorResult MeasureJacobianFloor(const CalibrationProblem& problem, int passes);
std::string FloorTable(const FloorResult& r);

// What the floor means for a whole solve: the first dataset solved by Ceres
// with the analytic DH Jacobian as its cost function (the same residuals,
// DENSE_NORMAL_CHOLESKY, LM, the job's tolerances), to compare with the
// engine's best setting. Every DH block on the path must be wholly free or
// wholly fixed, frames fixed; throws InputError otherwise.
// The summary (SolveSummary) is the last solve's.
struct FloorSolve : SolveSummary {
  std::vector<double> times_s;  // Ceres' total time per solve
};
FloorSolve SolveWithFloor(const CalibrationProblem& problem, int repeats, int threads);

}  // namespace calib::bench
