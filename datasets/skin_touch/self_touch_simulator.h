// Self-touch simulator (seed 000, II.B-C): a "true" robot that differs from the
// nominal model, the seed's self-touch solver on the single floating-base chain,
// and measurements as the robot would record them (noisy encoders, the mean
// of the activated taxels rather than the contact point).
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <filesystem>
#include <map>
#include <random>
#include <string>
#include <vector>

#include "datasets/scenario.h"
#include "datasets/skin_touch/skin_touch_dataset.h"
#include "models/base/reporter.h"
#include "models/kinematic_path.h"
#include "models/robot_model.h"

namespace calib {

struct SelfTouchOptions {
  static constexpr int kMaxSamples = 100000;
  int num_samples = 300;                        // successful touches kept for the fit
  int num_held_out = 200;                       // further touches kept for evaluation only
  uint64_t seed = 1;                            // every random draw follows from it
  double length_perturbation_m = 0.002;         // truth: a, d += U[-x, x]
  double angle_perturbation_rad = M_PI / 180;   // truth: alpha, offset += U[-x, x]
  double encoder_sigma_rad = 0.1 * M_PI / 180;  // Gaussian noise on recorded angles
  double activation_radius_m = 0.008;           // taxels within this distance of the contact fire
  double contact_offset_m = 0.004;              // contact point: a taxel + U(disc of this radius)
  double limit_margin_rad = M_PI / 180;         // touches keep this far from the joint limits
  double max_normal_angle_rad = M_PI / 3;       // angle(z_tip, -n) above this: not a touch
  double position_tolerance_m = 1e-6;           // solver contact tolerance (eps of eq. 2)
  std::string touched_link = "l_wrist_prosup";
  std::string touching_frame = "r_index_tip";
  // Variables held at a value during the touch (the seed holds the torso).
  std::map<std::string, double> fixed_variables = {{"torso_pitch", 0.0}, {"torso_roll", 0.0}, {"torso_yaw", 0.0}};
  int max_attempts_per_sample = 20;
  // Wrong contacts among the calibration samples (real skin data has them):
  // this fraction records the taxels around another taxel 2-6 cm from the
  // true contact (a neighbouring patch fired). Drawn from a stream of its
  // own, so the other samples are those of outlier_fraction 0.
  double outlier_fraction = 0;
  bool IsValid(const RobotModel& model, std::string* error) const;
};

// The iCub's self-touch chain as Roncone et al. 2014 calibrate it: from the
// touched left forearm's link back to the shoulders, then the right arm to
// the index finger; twelve joints, 48 DH values (examples/seed1/exp1.json's
// free set).
const std::vector<std::string>& IcubSelfTouchJoints();

// Nominal model with each joint's a, d and alpha, offset moved uniformly within
// the stated amounts.
RobotModel PerturbRobot(const RobotModel& nominal, double length_m, double angle_rad, std::mt19937_64* rng);

// What the self-touch solver moves: `ik_variables` (the variables of `path`,
// touched link -> fingertip, less the fixed ones) within [lower, upper] (one
// entry per IK variable).
struct SelfTouchChain {
  KinematicPath path;
  std::vector<int> ik_variables;
  std::vector<double> lower, upper;
};

// The seed's self-touch solver (eq. 2) on `chain` from `q_start` (all model
// variables): bring the fingertip onto `target.point` with its z axis as
// close as possible to -target.normal (touched link's frame), every IK
// variable within its bounds. Solved with Ceres: a weighted orientation +
// position stage, then a position-only polish.
struct SelfTouchSolution {
  bool success = false;
  std::vector<double> q;  // all model variables
  double position_error_m = 0;
  double normal_angle_rad = 0;  // angle between z_tip and -normal
};
SelfTouchSolution SolveSelfTouch(const RobotModel& robot,
                                 const SelfTouchChain& chain,
                                 const SkinContact& target,
                                 const std::vector<double>& q_start,
                                 const SelfTouchOptions& options);

struct SelfTouchSimulation {
  RobotModel truth;
  std::vector<SkinTouchSample> samples;   // measured: noisy angles, mean taxel position
  std::vector<SkinTouchSample> held_out;  // true angles of further touches
  int attempts = 0;
  int successes = 0;
  double position_sigma_m = 0;       // RMS per axis of p_e(truth, q_measured) - p_s, inliers
  // The skin's own error (its estimate on the surface minus the contact),
  // RMS per tangent axis and along the normal, inliers.
  double tangent_sigma_m = 0, normal_sigma_m = 0;
  double mean_normal_angle_rad = 0;  // mean angle between z_tip and -normal of the kept touches
  std::vector<int> outliers;         // indices into samples of the wrong contacts
};

// Writes dataset.json, samples.csv, held_out.csv and truth.json into the
// folder (written elsewhere first, it names the robot from its final place).
void WriteSelfTouchDataset(const DatasetFolder& folder,
                           const RobotModel& nominal,
                           const SelfTouchOptions& options,
                           const SelfTouchSimulation& sim);

// Progress every 25 touches through `reporter`.
SelfTouchSimulation SimulateSelfTouch(const RobotModel& nominal,
                                      const SelfTouchOptions& options,
                                      Reporter& reporter = SilentReporter());

// Closed-loop contacts (seed 000, section IV): a contact drawn as for a
// self-touch, then held while the redundant arms move — the self-touch solver
// from `configurations` random starts brings the fingertip to the same point
// (plus Gaussian contact_sigma_m per axis: how well a contact is held).
struct ClosedLoopOptions {
  int groups = 30;
  int configurations = 10;        // per group
  double contact_sigma_m = 5e-4;  // the fingertip's scatter about the held contact
  int max_attempts_per_configuration = 20;
  bool IsValid(std::string* error) const;
};

struct ClosedLoopGroup {
  int taxel = -1;                                        // id of the taxel touched
  Eigen::Vector3d contact = Eigen::Vector3d::Zero();     // true contact, touched link's frame [m]
  Eigen::Vector3d taxel_mean = Eigen::Vector3d::Zero();  // mean of the activated taxels (what the skin says)
  std::vector<std::vector<double>> q;                    // recorded angles (encoder noise)
};

struct ClosedLoopSimulation {
  RobotModel truth;  // the same truth as SimulateSelfTouch with the same seed
  std::vector<ClosedLoopGroup> groups;
  std::vector<std::vector<double>> held_out;  // true angles of further self-touches
  int attempts = 0;
  double position_sigma_m = 0;  // RMS per axis of p_e(truth, q_recorded) - contact
};

ClosedLoopSimulation SimulateClosedLoop(const RobotModel& nominal,
                                        const SelfTouchOptions& touch,
                                        const ClosedLoopOptions& loop,
                                        Reporter& reporter = SilentReporter());

}  // namespace calib
