// Camera-arm cube placement datasets (seed 002): the arm holds or has just
// placed the calibration cube, the head camera (or a fixed external sensor)
// locates it; each sample is the joint angles of arm and neck and the cube
// centre measured in the camera frame. Format: docs/formats.md.
#pragma once

#include <Eigen/Core>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "datasets/io/sample_io.h"
#include "models/robot_model.h"
#include "models/stereo_camera.h"

namespace calib {

struct CameraArmSample {
  std::vector<double> q;                               // every model variable [rad] (arm and neck)
  Eigen::Vector3d p_camera = Eigen::Vector3d::Zero();  // cube centre in the camera frame [m]
  std::string grasp = "top";                           // wrist orientation class: top (top-down) or side
  double yaw_rad = 0;                                  // wrist yaw within the class
  double weight = 1.0;
};

struct CameraArmDataset : SampleFiles<CameraArmSample> {
  std::string hand_frame = "hand";      // the cube centre in the hand
  std::string camera_frame = "camera";  // the sensor frame the cube is measured in
  bool has_stereo = false;              // noise from a stereo model (else position_sigma_m)
  StereoCamera stereo;
  // The recorded arm and neck angles' noise: its share of each point's error
  // is propagated into the stereo covariance (first order, nominal model).
  std::optional<double> encoder_sigma_rad;
};

// CSV columns: joint variables [rad], camera_x, camera_y, camera_z [m],
// optional grasp (top | side), yaw_rad, weight.
CameraArmDataset LoadCameraArmDataset(const std::filesystem::path& file, const RobotModel& model);
// The CSV columns of its samples after the joint columns (WriteSampleCsv, weight last).
SampleColumns<CameraArmSample> CameraArmColumns();
nlohmann::json StereoJson(const StereoCamera& stereo);

}  // namespace calib
