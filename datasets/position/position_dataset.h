// Point-position datasets: the measured position of a robot frame (a tool
// point, a reflector) in a reference frame (the root, or a sensor frame on the
// robot), with joint angles. A laser tracker or a probe gives such data; the
// analytic test cases of the identifiability analysis are built from it.
#pragma once

#include <Eigen/Core>
#include <filesystem>
#include <string>
#include <vector>

#include "datasets/io/sample_io.h"
#include "models/robot_model.h"

namespace calib {

struct PositionSample {
  std::vector<double> q;                        // every model variable [rad]
  Eigen::Vector3d p = Eigen::Vector3d::Zero();  // measured position [m]
  double weight = 1.0;
};

struct PositionDataset : SampleFiles<PositionSample> {
  std::string frame;                     // the measured frame
  std::string reference_frame = "root";  // the frame it is measured in
};

// CSV columns: joint variables [rad], x, y, z [m], optional weight.
PositionDataset LoadPositionDataset(const std::filesystem::path& file, const RobotModel& model);
// The CSV columns of its samples after the joint columns (WriteSampleCsv, weight last).
SampleColumns<PositionSample> PositionColumns();

}  // namespace calib
