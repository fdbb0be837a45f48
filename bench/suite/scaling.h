// Scaling study: how solve time and peak memory grow with the number of
// samples (300 -> 100 000) and of parameters (one arm -> both arms -> upper
// body with the torso). Simulated iCub position data (a tracker seeing the
// fingertips) at random configurations of a true robot whose set's joints
// differ from nominal by up to 2 mm and 1 degree per DH value; each case
// runs in a process of its own so that its peak resident memory is its own.
#pragma once

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "calib/engine/solve.h"

namespace calib::bench {

// The summary (SolveSummary) is the case's solve; of it the case's JSON
// carries jacobian_s and the steps (StepsJson) to the parent.
struct ScalingResult : SolveSummary {
  std::string set;  // right_arm | both_arms | upper_body
  int samples = 0, residuals = 0, parameters = 0;
  double build_s = 0;  // the residual blocks and the ceres::Problem
  double solve_s = 0;  // Ceres' total time
  double rms_error_before_m = 0, rms_error_after_m = 0;  // tip positions vs the simulated truth
  long peak_rss_kb = 0;                                  // of the case's process (filled by the parent)
  double process_s = 0;                                  // the case's process, wall time (filled by the parent)
};

const std::vector<std::string>& ScalingSets();

// One case in this process (the child's work).
ScalingResult RunScalingCase(const std::string& set, int samples, const std::string& source_dir);
nlohmann::json ToJson(const ScalingResult& r);
ScalingResult ScalingResultFromJson(const nlohmann::json& j);

}  // namespace calib::bench
