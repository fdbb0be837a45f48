#include "datasets/camera_arm/hand_eye_simulator.h"

#include <Eigen/Geometry>
#include <cmath>

#include "datasets/io/json_reader.h"
#include "datasets/io/robot_io.h"
#include "datasets/io/sample_io.h"
#include "models/base/interrupt.h"

namespace calib {

nlohmann::json HandEyeScenario::ToJson() const {
  return {{"seed", seed},
          {"truth_perturbation",
           {{"arm_length_m", arm_length_m},
            {"arm_angle_rad", arm_angle_rad},
            {"neck_length_m", neck_length_m},
            {"neck_angle_rad", neck_angle_rad},
            {"camera_translation_m", camera_translation_m},
            {"camera_rotation_rad", camera_rotation_rad}}},
          {"non_geometric", {{"compliance_factor", compliance_factor}, {"stretch_factor", stretch_factor}}},
          {"encoder_sigma_rad", encoder_sigma_rad},
          {"stereo", StereoJson(stereo)},
          {"table_z", table_z},
          {"cube_half_m", cube_half_m},
          {"grid_x", grid_x},
          {"grid_y", grid_y}};
}

HandEyeScenario HandEyeScenario::FromJson(const nlohmann::json& json, const std::string& file) {
  JsonObject top(json, file, "");
  HandEyeScenario s;
  s.seed = static_cast<uint64_t>(top.Int("seed", 0, 2147483647));
  JsonObject t = top.Object("truth_perturbation");
  s.arm_length_m = t.NumberIn("arm_length_m", 0, 0.1, "m");
  s.arm_angle_rad = t.NumberIn("arm_angle_rad", 0, 0.5, "rad");
  s.neck_length_m = t.NumberIn("neck_length_m", 0, 0.1, "m");
  s.neck_angle_rad = t.NumberIn("neck_angle_rad", 0, 0.5, "rad");
  s.camera_translation_m = t.NumberIn("camera_translation_m", 0, 0.5, "m");
  s.camera_rotation_rad = t.NumberIn("camera_rotation_rad", 0, 0.5, "rad");
  t.Finish();
  JsonObject n = top.Object("non_geometric");
  s.compliance_factor = n.NumberIn("compliance_factor", 0, 100, "");
  s.stretch_factor = n.NumberIn("stretch_factor", 0, 100, "");
  n.Finish();
  s.encoder_sigma_rad = top.NumberIn("encoder_sigma_rad", 0, 0.1, "rad");
  JsonObject st = top.Object("stereo");
  s.stereo.focal_px = st.Positive("focal_px", 1e6, "px");
  s.stereo.baseline_m = st.Positive("baseline_m", 10, "m");
  s.stereo.pixel_sigma = st.Sigma("pixel_sigma", 100, "px");
  st.Finish();
  s.table_z = top.NumberIn("table_z", -10, 10, "m");
  s.cube_half_m = top.Positive("cube_half_m", 1, "m");
  s.grid_x = top.Numbers("grid_x", -1);
  s.grid_y = top.Numbers("grid_y", -1);
  top.Has("joint_errors");  // written for people; rebuilt from the factors
  top.Finish();
  return s;
}

Eigen::Matrix3d GraspOrientation(const std::string& grasp, double yaw) {
  Eigen::Matrix3d R;
  if (grasp == "top") {
    R << -1, 0, 0, 0, 1, 0, 0, 0, -1;  // hand z down, x towards the robot
  } else {
    R << 0, 0, 1, 0, -1, 0, 1, 0, 0;  // hand z forward (approach), x up
  }
  return Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix() * R;
}

bool HandEyeScenario::IsValid(std::string* error) const {
  if (!(compliance_factor >= 0 && compliance_factor <= 100) || !(stretch_factor >= 0 && stretch_factor <= 100)) {
    *error = "compliance_factor and stretch_factor must lie in [0, 100] (0: no such error, 1: the nominal size)";
    return false;
  }
  if (!(encoder_sigma_rad >= 0 && encoder_sigma_rad <= 0.1)) {
    *error = "encoder_sigma_rad must lie in [0, 0.1] rad";
    return false;
  }
  return true;
}

bool HandEyeSystem::FitsRobot(const RobotModel& model, std::string* error) {
  const std::string who = "robot '" + model.name + "' does not fit the hand_eye scenario: ";
  Attachment hand, cam;
  if (!model.FrameAttachment("hand", &hand) || hand.chain < 0) {
    *error = who + "it has no frame 'hand' on an arm chain";
    return false;
  }
  if (!model.FrameAttachment("camera", &cam) || cam.chain < 0) {
    *error = who + "it has no frame 'camera' on a neck chain";
    return false;
  }
  const KinematicPath arm(model, Attachment(), hand), neck(model, Attachment(), cam);
  if (arm.Variables().size() != 7) {
    *error = who + "the path to 'hand' has " + std::to_string(arm.Variables().size()) +
             " joint variables, the scenario's arm (a WAM) has 7";
    return false;
  }
  if (neck.Variables().size() < 2) {
    *error = who + "the path to 'camera' has fewer than 2 joint variables (a pan and a tilt)";
    return false;
  }
  return WamJointErrors(1.0, 1.0).IsValid(model, error) || (*error = who + *error, false);
}

HandEyeKinematics MakeHandEyeKinematics(const RobotModel& model) {
  HandEyeKinematics k;
  Attachment hand, cam;
  model.FrameAttachment("hand", &hand);
  model.FrameAttachment("camera", &cam);
  k.hand = KinematicPath(model, Attachment(), hand);
  k.camera = KinematicPath(model, Attachment(), cam);
  k.arm_vars = k.hand.Variables();
  k.neck_vars = k.camera.Variables();
  k.rest.assign(model.variables.size(), 0.0);
  const double arm_rest[7] = {0.0, 0.8, 0.0, 1.8, 0.0, 0.5, 0.0};
  for (int j = 0; j < 7; ++j) k.rest[k.arm_vars[j]] = arm_rest[j];
  k.rest[k.neck_vars[1]] = -0.3;
  return k;
}

HandEyeSystem::HandEyeSystem(const RobotModel& nominal, const HandEyeScenario& scenario)
    : nominal_(nominal), scenario_(scenario), rng_(scenario.seed) {
  std::string error;
  if (!FitsRobot(nominal_, &error) || !scenario_.IsValid(&error)) throw InputError(error);
  // Truth: arm and neck DH moved separately, the camera frame moved and turned.
  truth_ = nominal_;
  truth_.name = nominal_.name + "_truth";
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (Joint& j : truth_.joints) {
    const bool neck = j.name.rfind("neck", 0) == 0;
    const double len = neck ? scenario_.neck_length_m : scenario_.arm_length_m;
    const double ang = neck ? scenario_.neck_angle_rad : scenario_.arm_angle_rad;
    PerturbJoint(len, ang, [&](double x) { return x * u(rng_); }, &j);
  }
  Frame& camera = truth_.frames[truth_.FrameIndex("camera")];
  Eigen::Matrix4d T = camera.T_parent_frame();
  for (int i = 0; i < 3; ++i) T(i, 3) += scenario_.camera_translation_m * u(rng_);
  const Eigen::Vector3d axis = Eigen::Vector3d(u(rng_), u(rng_), u(rng_)).normalized();
  T.topLeftCorner<3, 3>() =
      Eigen::AngleAxisd(scenario_.camera_rotation_rad, axis).toRotationMatrix() * T.topLeftCorner<3, 3>();
  camera.SetTransform(T);
  errors_ = WamJointErrors(scenario_.compliance_factor, scenario_.stretch_factor);

  k_ = MakeHandEyeKinematics(nominal_);
}

IkSetup HandEyeSystem::ArmSetup(const Eigen::Vector3d& target) const {
  // The redundancy as a function of the target: the rest posture faces it.
  IkSetup arm{k_.hand, k_.arm_vars, k_.rest};
  arm.rest[k_.arm_vars[0]] = std::atan2(target.y(), target.x());
  return arm;
}

bool HandEyeSystem::Touch(const RobotModel& model,
                          const Eigen::Vector3d& command,
                          const Eigen::Matrix3d& R,
                          Eigen::Vector3d* hand) const {
  const IkResult ik = SolvePose(model, ArmSetup(command), command, R, IkOptions());
  if (!ik.success) return false;
  const std::vector<double> q_real = errors_.Apply(truth_, ik.q);
  *hand = k_.hand.Evaluate(truth_, q_real.data()).topRightCorner<3, 1>();
  return true;
}

bool HandEyeSystem::Sense(const Eigen::Vector3d& world, const Eigen::Vector3d& look_at, Sensing* out) {
  Eigen::Vector3d aim = look_at;
  for (int pass = 0; pass < 2; ++pass) {
    const IkResult gaze = SolveGaze(nominal_, {k_.camera, k_.neck_vars, k_.rest}, aim, IkOptions());
    if (!gaze.success) return false;
    // The neck really goes where its (true) geometry takes the commanded angles.
    const Eigen::Matrix4d T = k_.camera.Evaluate(truth_, gaze.q.data());
    const Eigen::Vector3d p = T.topLeftCorner<3, 3>().transpose() * (world - T.topRightCorner<3, 1>());
    if (!(p.z() > 0.2)) return false;
    out->p_camera = scenario_.stereo.Sense(p, &rng_);
    out->q = gaze.q;
    std::normal_distribution<double> enc(0.0, scenario_.encoder_sigma_rad);
    for (int v : k_.neck_vars) out->q[v] += enc(rng_);
    aim = SensedPosition(nominal_, *out);
  }
  return true;
}

Eigen::Vector3d HandEyeSystem::SensedPosition(const RobotModel& model, const Sensing& s) const {
  const Eigen::Matrix4d T = k_.camera.Evaluate(model, s.q.data());
  return T.topLeftCorner<3, 3>() * s.p_camera + T.topRightCorner<3, 1>();
}

bool HandEyeSystem::Place(const Eigen::Vector3d& target, const std::string& grasp, double yaw, Placement* out) {
  const Eigen::Matrix3d R = GraspOrientation(grasp, yaw);
  const IkResult ik = SolvePose(nominal_, ArmSetup(target), target, R, IkOptions());
  if (!ik.success) return false;
  // The cube ends where the real arm puts it; the encoders read the command.
  const std::vector<double> q_real = errors_.Apply(truth_, ik.q);
  out->world = k_.hand.Evaluate(truth_, q_real.data()).topRightCorner<3, 1>();
  std::vector<double> q_measured = ik.q;
  std::normal_distribution<double> enc(0.0, scenario_.encoder_sigma_rad);
  for (int v : k_.arm_vars) q_measured[v] += enc(rng_);
  out->x_arm = k_.hand.Evaluate(nominal_, q_measured.data()).topRightCorner<3, 1>();
  Sensing s;
  if (!Sense(out->world, out->x_arm, &s)) return false;
  out->x_sensed = SensedPosition(nominal_, s);
  out->sample.q = s.q;
  for (int v : k_.arm_vars) out->sample.q[v] = q_measured[v];
  out->sample.p_camera = s.p_camera;
  out->sample.grasp = grasp;
  out->sample.yaw_rad = yaw;
  return true;
}

void WriteHandEyeDataset(const DatasetFolder& folder,
                         const HandEyeSystem& system,
                         const std::vector<HandEyeSystem::Placement>& placements,
                         int attempts) {
  std::vector<CameraArmSample> samples;
  int top = 0;
  for (const auto& p : placements) {
    samples.push_back(p.sample);
    top += p.sample.grasp == "top";
  }
  WriteSampleCsv(folder.dir / "samples.csv",
                 system.nominal(),
                 CameraArmColumns(),
                 samples,
                 "cube placements: encoder angles [rad] of arm and neck, cube centre in the camera frame [m]");
  nlohmann::json scenario = system.scenario().ToJson();
  scenario["joint_errors"] = system.joint_errors().ToJson();
  WriteJsonFile(folder.dir / "scenario.json", scenario);
  nlohmann::json meta = {{"kind", "camera_arm"},
                         {"description", "Simulated cube placements of seed 002 on " + system.nominal().name},
                         {"hand_frame", "hand"},
                         {"camera_frame", "camera"},
                         {"samples", "samples.csv"},
                         {"stereo", StereoJson(system.scenario().stereo)},
                         {"simulation",
                          {{"scenario", "scenario.json"},
                           {"placements", placements.size()},
                           {"attempts", attempts},
                           {"top_down", top},
                           {"side", static_cast<int>(placements.size()) - top}}}};
  PutStatedSigma(&meta, "encoder_sigma_rad", system.scenario().encoder_sigma_rad);  // the arm's and neck's
  folder.WriteDataset(system.truth(), meta);
}

std::vector<HandEyeSystem::Placement> HandEyeSystem::CollectCalibration(int* attempts) {
  std::vector<Placement> out;
  *attempts = 0;
  const double z = scenario_.table_z + scenario_.cube_half_m;
  struct Orientation {
    const char* grasp;
    double yaw;
  };
  for (const Orientation& o : {Orientation{"top", 0.0},
                               Orientation{"side", 0.0},
                               Orientation{"side", M_PI / 2},
                               Orientation{"side", -M_PI / 2}}) {
    for (double x : scenario_.grid_x) {
      for (double y : scenario_.grid_y) {
        ThrowIfInterrupted("simulating cube placements");
        ++*attempts;
        Placement p;
        if (Place(Eigen::Vector3d(x, y, z), o.grasp, o.yaw, &p)) out.push_back(p);  // unreachable: skipped
      }
    }
  }
  return out;
}

}  // namespace calib
