// `calib correct`: apply a calibration to new sensed points (objects to grasp,
// obstacles to avoid, as seed 002 notes): the kNN map on positions sensed with
// the nominal model, the calibrated model on raw camera measurements, or both
// (hybrid: the calibrated model, then the map of what it leaves).
#pragma once

#include <filesystem>
#include <memory>
#include <string>

#include "calib/seeds/knn_map.h"
#include "models/robot_model.h"

namespace calib {

struct CorrectionInputs {
  std::unique_ptr<KnnMap> map;        // optional
  std::unique_ptr<RobotModel> robot;  // optional: calibrated model
  std::string camera_frame = "camera";
};

// Reads `points` (CSV) and writes `out` (CSV): the input columns plus
// corrected_x, corrected_y, corrected_z. Without a robot the input has
// x, y, z (sensed, root frame); with one it has the camera frame's joint
// variables and camera_x, camera_y, camera_z. Optional columns grasp (top |
// side) and yaw_rad give the wrist orientation for the map (default: top, 0).
// Returns the number of points; throws InputError naming file and line.
int CorrectPoints(const CorrectionInputs& inputs,
                  const std::filesystem::path& points,
                  const std::filesystem::path& out);

}  // namespace calib
