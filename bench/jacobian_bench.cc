// Cost of one residual + Jacobian evaluation per sample on the seed-1 problem
// (300 self-touches, 12 links, 48 DH values), in one run, interleaved: the
// hand-derived analytic DH Jacobian (the floor, bench/analytic_dh.h), the
// engine's chain-rule cost (PathMeasurementCost), autodiff of the whole chain
// (DynamicAutoDiffCostFunction, the engine before) and central numeric
// differences. Prints a table and the ratios to the floor (bench/suite/floor.h;
// bench_suite runs the same with everything else).
//   build/bin/jacobian_bench [--job FILE] [--repeats 21]
#include <gflags/gflags.h>

#include <cstdio>

#include "bench/program.h"
#include "bench/suite/floor.h"
#include "calib/engine/job.h"
#include "models/base/errors.h"

DEFINE_string(job, "examples/seed1/exp1.json", "Job whose first dataset is a point-path kind (skin_touch, position).");
DEFINE_int32(repeats, 21, "Timed passes over the samples per method (interleaved; the median is reported).");

int main(int argc, char** argv) {
  calib::bench::StartProgram(&argc, &argv);
  try {
    const calib::CalibrationProblem problem = calib::LoadJob(FLAGS_job, calib::SilentReporter());
    const calib::bench::FloorResult r = calib::bench::MeasureJacobianFloor(problem, FLAGS_repeats);
    std::printf("Residual + Jacobian per sample, %d samples, %d path blocks (%s), median of %d interleaved passes\n\n",
                r.samples,
                r.path_blocks,
                FLAGS_job.c_str(),
                r.passes);
    std::printf("%s", calib::bench::FloorTable(r).c_str());
  } catch (const calib::InputError& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 1;
  }
  return 0;
}
