// libFuzzer target: a URDF robot. A URDF that loads must write back
// (CheckedCalibratedUrdf with its own model) and load again to the same
// forward kinematics of every frame, or be refused with a reason (markup the
// parser tolerates that the writer cannot edit: a run then keeps its other
// outputs and says why); a bad one must end in InputError.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string>
#include <vector>

#include "datasets/io/urdf_io.h"
#include "models/base/errors.h"
#include "models/kinematic_path.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  calib::RobotModel model;
  try {
    model = calib::RobotModelFromUrdf(text, "robot.urdf");
  } catch (const calib::InputError&) {
    return 0;
  }
  std::string why;
  const std::string written = calib::CheckedCalibratedUrdf(text, "robot.urdf", model, &why);
  if (written.empty()) {
    if (why.empty()) std::abort();  // a refusal names its reason
    return 0;
  }
  calib::RobotModel again;
  try {
    again = calib::RobotModelFromUrdf(written, "written.urdf");
  } catch (const calib::InputError&) {
    std::abort();  // what was written must load again
  }
  if (again.joints.size() != model.joints.size() || again.frames.size() != model.frames.size()) std::abort();
  std::vector<double> q;
  for (const calib::Variable& v : model.variables) q.push_back(0.5 * (v.lower + v.upper));
  for (size_t f = 0; f < model.frames.size(); ++f) {
    calib::Attachment a, b;
    if (!model.FrameAttachment(model.frames[f].name, &a) || !again.FrameAttachment(model.frames[f].name, &b)) {
      std::abort();
    }
    const Eigen::Matrix4d Ta = calib::KinematicPath(model, calib::Attachment(), a).Evaluate(model, q.data());
    const Eigen::Matrix4d Tb = calib::KinematicPath(again, calib::Attachment(), b).Evaluate(again, q.data());
    const double scale = 1.0 + Ta.cwiseAbs().maxCoeff();
    if (!((Ta - Tb).cwiseAbs().maxCoeff() <= 1e-9 * scale)) std::abort();
  }
  return 0;
}
