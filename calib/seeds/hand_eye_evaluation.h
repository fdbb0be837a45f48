// Seed 002's experiments on a simulated system: after a camera_arm
// calibration, touch test objects four ways and measure the distance between
// the real hand and the real object: uncalibrated (sensed position -> IK),
// the seed's kNN map, the parametric (calibrated) model, and the hybrid
// (calibrated model, then a kNN map of what it leaves).
#pragma once

#include <filesystem>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "calib/engine/calibration_problem.h"
#include "calib/seeds/knn_map.h"
#include "datasets/camera_arm/camera_arm_dataset.h"
#include "models/base/reporter.h"
#include "models/robot_model.h"

namespace calib {

// The JPL hand-eye study's test touches: Exp 1 (top-down at half the grid
// spacing), Exp 2 (from the side at 9 yaws), and, not in the study, top-down
// outside the calibration grid.
enum class HandEyeProtocol { kTopDown, kSide, kOutside };
// seed2_top_down | seed2_side | seed2_outside
const NameTable<HandEyeProtocol>& HandEyeProtocolNames();

struct HandEyeEvaluationOptions {
  HandEyeProtocol protocol = HandEyeProtocol::kTopDown;
  std::filesystem::path scenario;  // scenario.json of the simulated dataset
  KnnMapOptions knn;
};

// Reads the job's "evaluation" object (paths relative to the job's folder).
HandEyeEvaluationOptions ReadHandEyeEvaluation(const nlohmann::json& json,
                                               const std::string& file,
                                               const std::filesystem::path& dir);

// Makes "evaluation" a block job files may hold (calib/engine/job_blocks.h):
// read by ReadHandEyeEvaluation when the job loads, and it needs a camera_arm
// dataset first. Idempotent.
void RegisterHandEyeEvaluationJobBlock();

// The job's "evaluation" block, checked (nullopt when the job has none).
std::optional<HandEyeEvaluationOptions> JobHandEyeEvaluation(const CalibrationProblem& job);

struct HandEyeEvaluation {
  HandEyeProtocol protocol = HandEyeProtocol::kTopDown;
  int tests = 0;     // test touches every method completed
  int failures = 0;  // test touches dropped (not sensed, or IK failed for a method)
  double uncalibrated_m = 0, knn_m = 0, parametric_m = 0, hybrid_m = 0;  // mean errors
  nlohmann::json per_test;
  nlohmann::json knn_map, hybrid_map;  // the maps, as saved for `calib correct`
};

// `data`: the camera_arm placements the calibration used (they make the kNN
// maps); `nominal` and `calibrated`: the model before and after.
HandEyeEvaluation EvaluateHandEye(const CameraArmDataset& data,
                                  const RobotModel& nominal,
                                  const RobotModel& calibrated,
                                  const HandEyeEvaluationOptions& options,
                                  Reporter& reporter);
nlohmann::json ToJson(const HandEyeEvaluation& e);

}  // namespace calib
