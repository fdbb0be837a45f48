// `calib plan PLAN.json --out DIR`: how many poses, and which, before touching
// the robot (calib/analysis/plan.h).
#include "calib/analysis/plan.h"

#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include "calib/cli/cli_flags.h"
#include "calib/cli/cli_util.h"
#include "calib/cli/command.h"
#include "calib/report/plan_report.h"
#include "datasets/io/output_folder.h"

namespace calib::cli {
namespace {

constexpr const char* kUsage = "calib plan PLAN.json --out DIR [--quiet]";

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
  std::printf("  poses  predicted rms [mm]  random [mm]  Monte Carlo [mm]\n");
  for (const calib::PlanRow& r : plan.rows) {
    std::printf("  %5d  %18.4f  %11.4f  %16.4f\n",
                r.poses,
                1e3 * r.predicted_rms_m,
                1e3 * r.random_predicted_rms_m,
                1e3 * r.monte_carlo_rms_m);
  }
  std::printf("  all %d candidates: %.4f mm\n", options.candidates, 1e3 * plan.predicted_all_rms_m);
  const int recommended = calib::RecommendedPoses(plan);
  const std::string wanted = options.target_rms_m > 0 ? "the target" : "within twice that";
  if (recommended > 0) {
    std::printf("  fewest poses listed that predict %s: %d\n", wanted.c_str(), recommended);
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

const bool kRegistered = RegisterCommand(
    "plan",
    {kUsage,
     "How many poses, and which, before touching the robot: candidate configurations within the joint "
     "limits and the plan's workspace box (simulated measurements of the plan's tracker scenario), the "
     "identifiable parameters of the plan's free set, for each of the plan's numbers of poses a greedy and "
     "exchange selection on an observability index (or on the predicted accuracy itself: criterion "
     "\"accuracy\"), and the predicted accuracy of the calibrated model "
     "(the identifiable parameters' covariance propagated to the measured frame over test configurations), "
     "beside random choices and checked by a Monte Carlo study. A plan file is a job file with a \"plan\" "
     "block instead of \"datasets\" (docs/formats.md). Writes DIR/plan.json, plan.csv, plan.md, plan.html, "
     "plan.svg and poses/poses_N.csv (joint targets, rad).",
     {"out", "quiet", "plots"},
     PlanCommand,
     Arguments{1, 1, "plan file", {"--out"}}});

}  // namespace
}  // namespace calib::cli
