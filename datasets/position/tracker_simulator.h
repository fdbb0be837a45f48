// Simulated laser-tracker data: a reflector (SMR) on a robot's flange, its
// position measured by a tracker a few metres away whose pose in the robot's
// base (the registration) is only roughly known, at configurations drawn
// within the joint limits over a workspace box. The true robot differs from
// the nominal one in its DH values, the reflector offset and the tracker's
// pose; the noise is what trackers state, sigma = noise_m + noise_per_m *
// range. Registered as the "tracker" scenario of `calib simulate`; the
// dataset is of kind "position" (the reflector in the tracker frame).
#pragma once

#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "datasets/dataset.h"
#include "datasets/position/position_dataset.h"
#include "datasets/scenario.h"
#include "models/base/reporter.h"
#include "models/robot_model.h"

namespace calib {

struct TrackerScenario {
  uint64_t seed = 1;
  int samples = 150;                        // measured poses
  int held_out = 100;                       // configurations for the held-out reflector error
  std::string frame = "reflector";          // the measured frame (on the flange)
  std::string reference_frame = "tracker";  // the tracker's frame, attached to the root
  // When the robot has no `frame`: it is added on this joint (empty: the last
  // joint of the robot's longest chain) at this offset [m]; a missing
  // `reference_frame` is added at the root (identity). A job then lists both
  // under "frames" (dataset.json's setup_frames says how).
  std::string reflector_parent;
  std::vector<double> reflector_xyz = {0.0, 0.0, 0.05};
  // A true robot to measure instead of drawing one (e.g. another
  // simulation's truth.json, so that datasets of several kinds share one
  // truth): its DH values and other frames are kept, the tracker's and the
  // reflector's drawn as below. Empty: every DH value perturbed.
  std::string truth_file;
  double noise_m = 15e-6;  // tracker noise: sigma = noise_m + noise_per_m * range
  double noise_per_m = 6e-6;
  // > 0: the true tracker stands this far from the base (horizontally) at a
  // bearing within 45 degrees of the workspace box's direction (facing the
  // work) and a height in [0.3, 1.5] m, facing the base: its nominal pose
  // says nothing (the registration is unknown). 0: the nominal pose is a
  // rough guess, the truth off it by the two values below.
  double tracker_distance_m = 0;
  double registration_translation_m = 0.05;  // truth: the tracker frame moved by U[-x, x] per axis
  double registration_rotation_rad = 0.05;   // and turned by this about a random axis
  double reflector_offset_m = 0.01;          // truth: the reflector moved by U[-x, x] per axis
  double length_perturbation_m = 5e-4;       // truth: every a, d += U[-x, x]
  double angle_perturbation_rad = 1e-3;      // truth: every alpha, offset += U[-x, x]
  double encoder_sigma_rad = 0;              // Gaussian noise on recorded angles
  // Joint compliance, a non-geometric error no kinematic model holds: every
  // joint of the true robot gives way to the gravity torque of `payload_kg`
  // at the reflector, dq_j = compliance * tau_j with tau_j = -m g dz/dq_j
  // [rad / N m]; 0: none.
  double compliance_rad_per_nm = 0;
  double payload_kg = 2.0;
  // Reflector positions kept inside this box of the root frame [m].
  std::vector<double> workspace_min = {-0.8, -0.8, 0.05}, workspace_max = {0.8, 0.8, 1.0};
  // What a real cell allows (RunnablePose), checked on the true robot for
  // every drawn configuration: each joint this far inside its limits [rad];
  // every joint's frame and the reflector at or above the floor plane z =
  // floor_z_m of the root frame (just under the base: the frames at the
  // base's own level pass; -100: no floor); and, for a tracker that stands
  // beyond the robot's reach (RobotReach: one placed in the cell; a model's
  // abstract tracker at the base is not), the tracker sees the reflector:
  // the direction to it within reflector_cone_deg of the reflector's z axis
  // (the SMR's acceptance; 180: any) and the line of sight clear of the
  // arm, its links taken as capsules of radius link_radius_m around the
  // segments between consecutive joint frames (the line's last 2 radii
  // before the reflector left out: the link carrying it).
  double joint_margin_rad = 0.05;
  double floor_z_m = -0.01;
  double reflector_cone_deg = 30.0;
  double link_radius_m = 0.05;
  // Measured configurations given instead of drawn (ScenarioOptions::poses_file);
  // with drop_unrunnable_poses those the cell does not allow are left out
  // (a plan's own candidates), else every one is measured as given.
  std::vector<std::vector<double>> poses;
  bool drop_unrunnable_poses = false;
  // Reads the scenario's options (every key optional, unknown keys are errors).
  static TrackerScenario FromOptions(const ScenarioOptions& options);
  nlohmann::json ToJson() const;
};

struct TrackerSimulation {
  RobotModel truth;
  std::vector<PositionSample> samples;   // measured angles, noisy positions in the tracker frame
  std::vector<PositionSample> held_out;  // true angles and positions
  int attempts = 0;
  int dropped_poses = 0;        // given poses the cell does not allow (drop_unrunnable_poses)
  double position_sigma_m = 0;  // RMS of the stated per-measurement sigma
  double mean_range_m = 0;      // tracker to reflector
};

TrackerSimulation SimulateTracker(const RobotModel& nominal, const TrackerScenario& scenario, Reporter& reporter);

// Whether configuration `q` of `robot` (with the scenario's frames) is one
// the cell allows (TrackerScenario: limits margin, floor, line of sight);
// false with the reason in `why`.
bool RunnablePose(const RobotModel& robot, const TrackerScenario& scenario, const std::vector<double>& q, std::string* why);

// The simulation as an in-memory "position" dataset named `name` of the
// robot `nominal` (which has the scenario's frames): the measurements
// weighted by their own sigma, the noise stated, the simulated truth and the
// held-out configurations (calib plan's candidates, studies and tests).
Dataset TrackerDataset(const RobotModel& nominal,
                       const TrackerScenario& scenario,
                       const TrackerSimulation& simulation,
                       const std::string& name);

// `nominal` with the frames the scenario measures added where it lacks them,
// and those frames as a job's "frames" entries.
RobotModel WithTrackerFrames(const RobotModel& nominal, const TrackerScenario& s, nlohmann::json* added);

}  // namespace calib
