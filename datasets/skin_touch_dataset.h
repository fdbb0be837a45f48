// Skin-touch datasets on disk: a JSON metadata file naming the robot, the
// touched link and the touching frame, a CSV of samples (joint angles in rad
// and the activated taxels), and optionally the simulated true robot with
// held-out configurations. Format: docs/formats.md.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include "models/robot_model.h"

namespace calib {

struct SkinTouchSample {
  std::vector<double> q;       // every model variable [rad]; absent columns are 0
  std::vector<int> taxels;     // activated taxel ids
  Eigen::Vector3d p_s = Eigen::Vector3d::Zero();  // mean taxel position, touched link frame [m]
  double weight = 1.0;
  int line = 0;                // CSV line, for messages
};

struct SkinTouchDataset {
  std::filesystem::path file;          // the metadata file
  std::filesystem::path robot_file;    // robot the samples were taken with (may be empty)
  std::string touched_link;            // joint whose frame holds the touched taxels
  std::string touching_frame;          // frame that touches (a fingertip)
  double position_sigma_m = -1;        // stated noise of p_s per axis; <= 0: not stated
  std::filesystem::path truth_file;    // simulated true robot (may be empty)
  nlohmann::json metadata;             // the whole metadata file, for reports
  std::vector<SkinTouchSample> samples;
  std::vector<SkinTouchSample> held_out;
};

// Loads and checks a dataset against `model`: required columns present, no
// unknown columns, finite angles within the joint limits, known taxels on the
// touched link.
SkinTouchDataset LoadSkinTouchDataset(const std::filesystem::path& file, const RobotModel& model);

// p_s of a set of taxels: the mean of their positions (seed 000, II.C.1).
Eigen::Vector3d MeanTaxelPosition(const RobotModel& model, const std::vector<int>& taxels);

// Writes samples as CSV with one column per model variable, `taxels`, `weight`.
void WriteSkinTouchSamples(const std::filesystem::path& file,
                           const RobotModel& model,
                           const std::vector<SkinTouchSample>& samples,
                           const std::string& comment);

}  // namespace calib
