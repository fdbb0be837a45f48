// `calib plan PLAN.json --out DIR`: how many poses, and which, before touching
// the robot (calib/analysis/plan.h).
#include "calib/analysis/plan.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include "calib/cli/cli_flags.h"
#include "calib/cli/cli_util.h"
#include "calib/cli/command.h"
#include "calib/report/plan_report.h"
#include "datasets/io/output_folder.h"
#include "models/base/quantity.h"

namespace calib::cli {
namespace {

constexpr const char* kPlanUsage = "calib plan PLAN.json --out DIR [--noplots] [--quiet]";

// The table's values in one unit, µm when every one is below 1 mm; NaN: "n/a".
struct TableUnit {
  double scale = 1e3;
  const char* name = "mm";
};

TableUnit UnitOf(const calib::Plan& plan) {
  double largest = 0;
  std::vector<double> values = {plan.predicted_all_rms_m};
  for (const calib::PlanRow& r : plan.rows) {
    values.insert(values.end(), {r.predicted_rms_m, r.random_predicted_rms_m, r.monte_carlo_rms_m});
  }
  for (double v : values) {
    if (std::isfinite(v)) largest = std::max(largest, v);
  }
  return largest < 1e-3 ? TableUnit{1e6, "µm"} : TableUnit{};
}

std::string Cell(double metres, const TableUnit& unit) {
  return std::isfinite(metres) ? calib::SignificantDigits(metres * unit.scale) : "n/a";
}

// The table (detail lines: not with --quiet), then the final lines: the
// recommendation and what was written.
void PrintPlan(const calib::CalibrationProblem& problem,
               const calib::PlanOptions& options,
               const calib::Plan& plan,
               const std::filesystem::path& out) {
  std::printf("%s: %d free values, %d identifiable; %d candidates, %d test configurations\n",
              problem.name.c_str(),
              plan.free_parameters,
              plan.base_parameters,
              options.candidates,
              options.test_configurations);
  const TableUnit unit = UnitOf(plan);
  char line[200];
  std::snprintf(
      line, sizeof line, "  poses  predicted rms [%s]  random [%s]  Monte Carlo [%s]", unit.name, unit.name, unit.name);
  PrintDetail(line);
  for (const calib::PlanRow& r : plan.rows) {
    std::snprintf(line,
                  sizeof line,
                  "  %5d  %18s  %11s  %16s",
                  r.poses,
                  Cell(r.predicted_rms_m, unit).c_str(),
                  Cell(r.random_predicted_rms_m, unit).c_str(),
                  Cell(r.monte_carlo_rms_m, unit).c_str());
    PrintDetail(line);
  }
  PrintDetail("  all " + std::to_string(options.candidates) +
              " candidates: " + calib::Length(plan.predicted_all_rms_m));
  const int recommended = calib::RecommendedPoses(plan);
  const std::string wanted = options.target_rms_m > 0
                                 ? "the target (" + calib::Length(options.target_rms_m) + ")"
                                 : "within twice that of all " + std::to_string(options.candidates) + " candidates (" +
                                       calib::Length(plan.predicted_all_rms_m) + ")";
  if (recommended > 0) {
    double predicted = 0;
    for (const calib::PlanRow& r : plan.rows) {
      if (r.poses == recommended) predicted = r.predicted_rms_m;
    }
    std::printf("  fewest poses listed that predict %s: %d (predicted rms %s)\n",
                wanted.c_str(),
                recommended,
                calib::Length(predicted).c_str());
  } else {
    std::printf("  no number of poses listed predicts %s: plan more\n", wanted.c_str());
  }
  std::printf("wrote %s/{plan.json,plan.csv,plan.md,plan.html%s,test_configurations.csv,poses/}\n",
              out.c_str(),
              std::filesystem::exists(out / "plan.svg") ? ",plan.svg" : "");
}

int PlanCommand(const std::vector<std::string>& args) {
  StderrReporter reporter;
  calib::PlanOptions options;
  std::vector<std::vector<double>> candidates;
  const calib::CalibrationProblem problem = calib::LoadPlan(args[0], reporter, &options, &candidates);
  calib::OutputFolder out(FLAGS_out, "plan");
  const calib::Plan plan = calib::MakePlan(problem, options, candidates, reporter);
  out.Write([&](const std::filesystem::path& dir) { calib::WritePlanOutputs(plan, args[0], dir, FLAGS_plots); });
  PrintNotes(out.notes());
  PrintPlan(problem, options, plan, out.path());
  return 0;
}

const bool kPlanRegistered = RegisterCommand(
    "plan",
    {kPlanUsage,
     "How many poses, and which, before touching the robot: candidate configurations within the joint "
     "limits and the plan's workspace box (simulated measurements of the plan's tracker scenario), the "
     "identifiable parameters of the plan's free set, for each of the plan's numbers of poses a greedy and "
     "exchange selection on an observability index (or on the predicted accuracy itself: criterion "
     "\"accuracy\"), and the predicted accuracy of the calibrated model "
     "(the identifiable parameters' covariance propagated to the measured frame over test configurations), "
     "beside random choices and checked by a Monte Carlo study. A plan file is a job file with a \"plan\" "
     "block instead of \"datasets\" (docs/formats.md). Writes DIR/plan.json, plan.csv, plan.md, plan.html, "
     "test_configurations.csv, poses/poses_N.csv (joint targets, rad) and, with --plots, plan.svg. Prints the "
     "table of predicted accuracy per number of poses and the fewest poses that reach the plan's target_rms_m "
     "(without one: twice the accuracy of every candidate measured).",
     {"out", "quiet", "plots"},
     PlanCommand,
     Arguments{1, 1, "plan file (PLAN.json)", {kOutFolder}}});

}  // namespace
}  // namespace calib::cli
