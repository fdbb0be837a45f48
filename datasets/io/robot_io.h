// Robot model files (models/robots/*.json): load with strict checking, save in
// the same format so a calibrated model loads like any other. Format: docs/formats.md.
#pragma once

#include <filesystem>
#include <nlohmann/json.hpp>

#include "datasets/io/json_reader.h"
#include "models/robot_model.h"

namespace calib {

// Why `model` written as a robot file would not read back (a value beyond
// the readers' rules, e.g. a set-up frame past 100 m), named as `name`; empty
// when it would.
std::string RobotFileProblem(const RobotModel& model, const std::string& name);

// A URDF (IsUrdfFile, datasets/io/urdf_io.h) is read as URDF, anything else as robot.json.
RobotModel LoadRobotModel(const std::filesystem::path& file);
RobotModel RobotModelFromJson(const nlohmann::json& json, const std::string& file);
// Appends the frames listed under `key` of `owner` ({"name", "parent": a joint
// or "root", "transform": {"xyz", "rpy" | "rotation"}}, the transform
// optional: the identity) to `model`; the caller finalizes it.
void AddFrames(JsonObject& owner, const std::string& key, RobotModel* model);
// The model's values as a table to type into a controller, lengths in mm and
// angles in degrees: "element,convention,parameter,unit,nominal,calibrated,
// change", one row per joint value and per frame translation and
// roll-pitch-yaw (and a chain's base transform where it is not the identity,
// convention "base"); `calibrated` has `nominal`'s joints, chains and frames.
std::string JointTableCsv(const RobotModel& nominal, const RobotModel& calibrated);
nlohmann::json RobotModelToJson(const RobotModel& model);
// Why `model` written as a robot file would not read back (a value beyond
// the readers' rules, e.g. a set-up frame past 100 m), named as `name`; empty
// when it would. An angle past a whole turn is written within one.
std::string RobotFileProblem(const RobotModel& model, const std::string& name);
// Writes `model`; throws (naming the value) when it would not read back.
void SaveRobotModel(const RobotModel& model, const std::filesystem::path& file);

}  // namespace calib
