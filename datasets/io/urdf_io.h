// Robot models from URDF, and calibrated models written back into the URDF
// they came from. The file is parsed by urdfdom (Debian's liburdfdom-dev);
// the tree becomes:
//   - every revolute, continuous or prismatic joint a joint of convention
//     origin (xyz, rpy, axis, and a zero offset), named as in the URDF, its
//     variable the joint's name (a mimic joint with multiplier 1 shares the
//     mimicked joint's variable, the mimic offset in its offset);
//   - a fixed joint with movable joints below it a fixed joint (its origin,
//     6 values, calibratable like any other);
//   - a link below the last movable joint of its branch (reached through fixed
//     joints only: a flange, a tool, a reflector) a frame named after the link;
//   - one chain per branch, from the root link to the branch's last movable
//     joint, named after that joint's child link.
// Floating and planar joints, and mimic multipliers other than 1, are refused.
#pragma once

#include <filesystem>
#include <string>

#include "models/robot_model.h"

namespace calib {

// `xml` is the URDF text, `file` names it in messages.
RobotModel RobotModelFromUrdf(const std::string& xml, const std::string& file);
RobotModel LoadUrdf(const std::filesystem::path& file);

// True when `file` is a URDF: named .urdf (any case), or named otherwise
// (robot.xml) but not .json and starting, past blanks and a byte-order mark,
// with '<'. A robot model is JSON otherwise.
bool IsUrdfFile(const std::filesystem::path& file);

// The URDF text `xml` (what `model` was read from) with the origins of its
// joints set to `model`'s values: each joint's zero offset folded into its
// origin (a revolute joint's rotation about its axis, a prismatic joint's
// slide along it), each frame's fixed joint set so that the frame sits where
// the model has it. Nothing else of the text changes: other elements,
// attributes, comments and layout are kept byte for byte. Throws InputError
// when the text does not fit the model (a joint or frame it does not have).
std::string CalibratedUrdf(const std::string& xml, const std::string& file, const RobotModel& model);

// CalibratedUrdf checked by reading its output back: every frame of the URDF
// must sit where `model` puts it (1e-9 m, 1e-9 rad) at configurations within
// the limits. Returns the text, or an empty string with the reason in `why`
// (markup the parser tolerates but the writer cannot edit safely, a text that
// does not fit the model): a run then keeps its other outputs and says so.
std::string CheckedCalibratedUrdf(const std::string& xml,
                                  const std::string& file,
                                  const RobotModel& model,
                                  std::string* why);

}  // namespace calib
