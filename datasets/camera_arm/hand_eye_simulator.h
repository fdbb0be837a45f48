// Seed 002's system, simulated: a true robot that differs from the nominal one
// geometrically (arm and neck DH, camera extrinsics) and non-geometrically
// (cable stretch, gravity compliance), a stereo head, and the seed's
// protocols. Calibration data: the arm places the cube at grid positions on a
// table, withdraws, the neck points the camera at it (twice: at the arm's FK
// position, then at the first sensed position) and the stereo pair locates it.
// Test: an object on the table is sensed, a method turns the sensed position
// into a command, the arm is driven there by IK, and the error is the distance
// between the real hand and the real object.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <random>
#include <string>
#include <vector>

#include "datasets/camera_arm/camera_arm_dataset.h"
#include "datasets/scenario.h"
#include "datasets/simulators/inverse_kinematics.h"
#include "datasets/simulators/joint_errors.h"
#include "models/kinematic_path.h"
#include "models/robot_model.h"
#include "models/stereo_camera.h"

namespace calib {

struct HandEyeScenario {
  uint64_t seed = 2;
  double arm_length_m = 0.003;              // truth: arm a, d += U[-x, x]
  double arm_angle_rad = 0.4 * M_PI / 180;  // truth: arm alpha, offset += U[-x, x]
  double neck_length_m = 0.003;
  double neck_angle_rad = 0.6 * M_PI / 180;
  double camera_translation_m = 0.01;             // truth: camera frame moved by U[-x, x] per axis
  double camera_rotation_rad = 4.0 * M_PI / 180;  // and turned by this about a random axis
  double compliance_factor = 2.0;                 // WamJointErrors scales (0: geometric errors only)
  double stretch_factor = 1.0;
  double encoder_sigma_rad = 0.0005;  // recorded arm and neck angles
  StereoCamera stereo;
  double table_z = -0.25;      // table top in the root frame [m]
  double cube_half_m = 0.063;  // the 0.126 m cube
  // Calibration grid (seed: 0.25 m left-right, 0.2 m front-back).
  std::vector<double> grid_x = {0.4, 0.6, 0.8};
  std::vector<double> grid_y = {-0.375, -0.125, 0.125, 0.375};
  nlohmann::json ToJson() const;
  // Strict reading of ToJson()'s output (scenario.json of a simulated dataset).
  static HandEyeScenario FromJson(const nlohmann::json& json, const std::string& file);
  // Ranges of the factors and noise levels (what the CLI flags can set).
  bool IsValid(std::string* error) const;
};

// Wrist orientations of the protocol: top-down, or from the side with the
// hand's approach direction turned by `yaw` about the vertical (0: from the
// front, +pi/2: from the right side).
Eigen::Matrix3d GraspOrientation(const std::string& grasp, double yaw);

// The WAM cell's kinematics on `model`: the paths from the root to "hand" and
// to "camera", the arm's and the neck's variables along them, and the rest
// posture the IK starts from (the arm's elbow bent, the head tilted down).
// The model must have both frames (HandEyeSystem::FitsRobot).
struct HandEyeKinematics {
  KinematicPath hand, camera;  // structural: evaluate with any model
  std::vector<int> arm_vars, neck_vars;
  std::vector<double> rest;
};
HandEyeKinematics MakeHandEyeKinematics(const RobotModel& model);

class HandEyeSystem {
 public:
  // Throws InputError when `nominal` lacks what the scenario needs (a "hand"
  // frame at the end of a 7-joint arm chain, a "camera" frame on a neck).
  HandEyeSystem(const RobotModel& nominal, const HandEyeScenario& scenario);
  // Whether `model` has what the scenario needs; false with the reason.
  static bool FitsRobot(const RobotModel& model, std::string* error);

  const RobotModel& nominal() const { return nominal_; }
  const RobotModel& truth() const { return truth_; }
  const JointErrorModel& joint_errors() const { return errors_; }
  const HandEyeScenario& scenario() const { return scenario_; }

  struct Placement {
    CameraArmSample sample;           // recorded: encoder angles, camera measurement
    Eigen::Vector3d world;            // where the cube really is
    Eigen::Vector3d x_arm, x_sensed;  // as the nominal models compute them
  };
  // Places the cube at `target` with orientation `R` (IK on the nominal arm),
  // then senses it. False when the target is not reachable.
  bool Place(const Eigen::Vector3d& target, const std::string& grasp, double yaw, Placement* out);

  struct Sensing {
    std::vector<double> q;     // neck angles (all variables; arm at rest)
    Eigen::Vector3d p_camera;  // measured, camera frame
  };
  // Points the camera at `look_at` (nominal neck), senses, re-points at the
  // sensed position and senses again (seed III.A step 3).
  bool Sense(const Eigen::Vector3d& world, const Eigen::Vector3d& look_at, Sensing* out);
  // x_sensed of a sensing under `model`'s neck and camera.
  Eigen::Vector3d SensedPosition(const RobotModel& model, const Sensing& s) const;
  // The hand's real position after commanding IK_model(command, R): the arm's
  // joints follow the encoders through the true robot's joint errors.
  bool Touch(const RobotModel& model,
             const Eigen::Vector3d& command,
             const Eigen::Matrix3d& R,
             Eigen::Vector3d* hand) const;

  // The seed's calibration data: the grid at top-down and three side yaws.
  std::vector<Placement> CollectCalibration(int* attempts);

 private:
  // The arm's IK towards `target`: from the rest posture turned to face it.
  IkSetup ArmSetup(const Eigen::Vector3d& target) const;
  RobotModel nominal_, truth_;
  HandEyeScenario scenario_;
  JointErrorModel errors_;
  std::mt19937_64 rng_;
  HandEyeKinematics k_;
};

// Writes a camera_arm dataset of `placements` into the folder: dataset.json (with the
// stereo model), samples.csv, truth.json (the true geometry) and scenario.json
// (everything needed to rebuild the true robot, its joint errors and the test
// protocols).
void WriteHandEyeDataset(const DatasetFolder& folder,
                         const HandEyeSystem& system,
                         const std::vector<HandEyeSystem::Placement>& placements,
                         int attempts);

}  // namespace calib
