// Seed 002's experiments on a simulated system: after a camera_arm
// calibration, touch test objects four ways and measure the distance between
// the real hand and the real object: uncalibrated (sensed position -> IK),
// the seed's kNN map, the parametric (calibrated) model, and the hybrid
// (calibrated model, then a kNN map of what it leaves).
#pragma once

#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "calib/seeds/knn_map.h"
#include "datasets/camera_arm/camera_arm_dataset.h"
#include "models/base/reporter.h"
#include "models/robot_model.h"

namespace calib {

struct HandEyeEvaluationOptions {
  std::string protocol;            // seed2_top_down (Exp 1) | seed2_side (Exp 2) | seed2_outside
  std::filesystem::path scenario;  // scenario.json of the simulated dataset
  KnnMapOptions knn;
};

// Reads the job's "evaluation" object (paths relative to the job's folder).
HandEyeEvaluationOptions ReadHandEyeEvaluation(const nlohmann::json& json,
                                               const std::string& file,
                                               const std::filesystem::path& dir);

struct HandEyeEvaluation {
  std::string protocol;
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
