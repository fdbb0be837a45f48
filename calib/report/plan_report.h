// What `calib plan` leaves in its output folder: plan.json (numbers for
// programs), plan.csv (the table), plan.md and plan.html with plan.svg (the
// predicted accuracy against the number of poses), and poses/poses_N.csv, the
// joint targets of each number of poses to drive the robot to (also readable
// by `calib correct --targets`).
#pragma once

#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>

#include "calib/analysis/plan.h"
#include "calib/report/report.h"

namespace calib {

nlohmann::json PlanJson(const Plan& plan, const std::string& plan_file);
Report PlanReport(const Plan& plan, const std::string& plan_file, bool with_plot);
// The smallest number of poses whose selection predicts the plan's
// target_rms_m, or without a target at most twice the error of every
// candidate measured (0: none listed does).
int RecommendedPoses(const Plan& plan);
// Writes every file into `dir` (an output folder's temporary).
void WritePlanOutputs(const Plan& plan, const std::string& plan_file, const std::filesystem::path& dir, bool plots);

}  // namespace calib
