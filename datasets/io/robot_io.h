// Robot model files (models/robots/*.json): load with strict checking, save in
// the same format so a calibrated model loads like any other. Format: docs/formats.md.
#pragma once

#include <filesystem>
#include <nlohmann/json.hpp>

#include "models/robot_model.h"

namespace calib {

// A .urdf file is read as URDF (datasets/io/urdf_io.h), anything else as robot.json.
RobotModel LoadRobotModel(const std::filesystem::path& file);
RobotModel RobotModelFromJson(const nlohmann::json& json, const std::string& file);
nlohmann::json RobotModelToJson(const RobotModel& model);
void SaveRobotModel(const RobotModel& model, const std::filesystem::path& file);

}  // namespace calib
