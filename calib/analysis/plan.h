// `calib plan`: how many poses, and which, before touching the robot. From
// the model alone: candidate configurations within the joint limits whose
// measured frame lies in a workspace box (drawn by the tracker scenario's
// simulator), the identifiable (base) parameters of the job's free set, for
// each number of poses N a greedy + exchange selection on an observability
// index, and the accuracy that N poses predict: the covariance C of the base
// parameters propagated to the measured frame at test configurations drawn
// over the same workspace,
//
//   predicted rms = sqrt(mean_i tr(J_i C J_i^T))   [m],
//
// J_i the frame's position Jacobian in metres at test configuration i (the
// model's error there, the measurement noise not included). Beside it the
// same for random choices of N candidates, and a Monte Carlo check of every
// row: fresh noise on the chosen poses of a true robot that differs from the
// nominal one as the scenario draws it, one solve per draw, and the rms error
// of the calibrated prediction against the truth at the test configurations.
#pragma once

#include <cstdint>
#include <filesystem>
#include <limits>
#include <string>
#include <vector>

#include "calib/analysis/pose_selection.h"
#include "calib/engine/calibration_problem.h"
#include "datasets/position/tracker_simulator.h"
#include "models/base/reporter.h"

namespace calib {

struct PlanOptions {
  TrackerScenario scenario;  // the candidates' and the Monte Carlo truth's simulation
  int candidates = 500;
  // The user's own candidate configurations (a CSV, one column per joint
  // variable) instead of drawn ones: those the cell does not allow (the
  // scenario's limits margin, floor and line of sight) are left out.
  std::filesystem::path candidates_file;
  int candidates_given = 0;    // rows of candidates_file
  int candidates_dropped = 0;  // of them, not allowed by the cell
  int test_configurations = 200;
  std::vector<int> pose_counts = {15, 20, 30, 50, 80};  // ascending
  // O1 | O3 | O4 (calib/analysis/pose_selection.h), or "accuracy": the O1
  // choice exchanged on the predicted accuracy itself (I-optimal: the mean
  // predicted squared error over the test configurations).
  PoseCriterion criterion = PoseCriterion::kO1;
  int random_subsets = 20;  // random choices of N scored beside the selection
  int draws = 50;           // Monte Carlo draws per row; 0: no check
  // The accuracy wanted [m]: the plan names the fewest poses that predict it
  // (0: the fewest within twice the error of every candidate measured).
  double target_rms_m = 0;
  uint64_t seed = 1;
};

struct PlanRow {
  static constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
  int poses = 0;
  std::vector<int> indices;   // the chosen candidates, ascending
  double index = 0;           // the criterion on the chosen poses ("accuracy": the predicted rms [m])
  double index_random = 0;    // its mean over random choices
  bool identifiable = false;  // the chosen poses determine every base parameter
  double predicted_rms_m = kNaN;
  double predicted_max_m = kNaN;  // at the worst test configuration
  // Median over the random choices that determine every base parameter
  // (`random_identifiable` of `random_subsets`).
  double random_predicted_rms_m = kNaN;
  int random_identifiable = 0;
  double monte_carlo_rms_m = kNaN;  // held-out rms over the draws; NaN: not run
  int monte_carlo_draws = 0;
  int monte_carlo_converged = 0;
  std::string monte_carlo_message;  // why it did not run or failed
};

struct Plan {
  PlanOptions options;
  std::string robot;
  std::string frame, reference_frame;
  int free_parameters = 0;
  int base_parameters = 0;
  std::vector<std::string> dependent;  // free values the data cannot separate: held at nominal
  double sigma_m = 0;                  // rms of the stated measurement sigma
  double mean_range_m = 0;
  double predicted_all_rms_m = PlanRow::kNaN;  // every candidate measured
  double index_all = 0;
  std::vector<std::vector<double>> candidate_configurations;  // every model variable [rad]
  std::vector<std::vector<double>> test_configurations;       // where the accuracy is predicted
  std::vector<std::string> variable_names;                    // the model's variables
  std::vector<PlanRow> rows;
};

// The "plan" block of a plan file (`file` names it and anchors a
// candidates_file); throws InputError naming the key.
PlanOptions ReadPlanOptions(JsonObject plan, const std::filesystem::path& file);

// Reads a plan file: a job file (robot, frames, parameters, identifiability,
// analysis, solver) whose "plan" block replaces "datasets" (docs/formats.md);
// the candidates and the test configurations are simulated on reading.
// The candidates' configurations (every model variable, rad) into
// `candidates`. Throws InputError naming the file and key.
CalibrationProblem LoadPlan(const std::filesystem::path& file,
                            Reporter& reporter,
                            PlanOptions* options,
                            std::vector<std::vector<double>>* candidates);

// The plan for what LoadPlan read (progress through `reporter`).
Plan MakePlan(const CalibrationProblem& problem,
              const PlanOptions& options,
              const std::vector<std::vector<double>>& candidates,
              Reporter& reporter);

}  // namespace calib
