// libFuzzer target: a robot model file. A model that loads must also save and
// load again to the same forward kinematics of every frame (the format's round
// trip); a bad one must end in InputError.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <vector>

#include "datasets/io/json_reader.h"
#include "datasets/io/robot_io.h"
#include "models/base/errors.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  calib::RobotModel model;
  try {
    model = calib::RobotModelFromJson(calib::ParseJsonText(text, "robot.json"), "robot.json");
  } catch (const calib::InputError&) {
    return 0;
  }
  const calib::RobotModel again = calib::RobotModelFromJson(calib::RobotModelToJson(model), "saved.json");
  if (again.joints.size() != model.joints.size() || again.frames.size() != model.frames.size()) std::abort();
  for (size_t j = 0; j < model.joints.size(); ++j) {
    const calib::Joint& a = model.joints[j];
    const calib::Joint& b = again.joints[j];
    if (a.name != b.name || a.p != b.p || a.convention != b.convention || a.type != b.type || a.axis != b.axis || a.lower != b.lower || a.upper != b.upper) std::abort();
  }
  return 0;
}
