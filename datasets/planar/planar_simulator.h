// Simulated planar-contact data: a probe on the robot touches planes of known
// true pose (a table and the walls of a fixture) in configurations drawn
// within the joint limits; the true robot differs from the nominal one in its
// DH values and in the pose of the frame the planes are given in (the robot's
// mounting, to be calibrated). Registered as the "planar" scenario of
// `calib simulate`. No collision model: touches only keep the probe on the
// free side of every plane.
#pragma once

#include <filesystem>
#include <nlohmann/json.hpp>
#include <random>
#include <string>
#include <vector>

#include "datasets/planar/planar_dataset.h"
#include "datasets/scenario.h"
#include "models/base/reporter.h"
#include "models/robot_model.h"

namespace calib {

struct PlanarScenario {
  uint64_t seed = 1;
  int samples = 150;                      // touches for calibration, spread over the touched planes
  int held_out = 100;                     // configurations for held-out probe error
  std::string frame = "probe";            // the touching frame
  std::string reference_frame = "world";  // the frame the planes are given in
  std::vector<Plane> planes;              // true planes (default: a table and two walls of a corner)
  std::vector<std::string> touch;         // planes touched (empty: all)
  double frame_translation_m = 0.01;      // truth: the reference frame moved by U[-x, x] per axis
  double frame_rotation_rad = 0.02;       // and turned by this about a random axis
  double length_perturbation_m = 5e-4;    // truth: every a, d += U[-x, x]
  double angle_perturbation_rad = 1e-3;   // truth: every alpha, offset += U[-x, x]
  double plane_guess_error_m = 0;         // initial plane offsets off by U[-x, x] (0: the planes are known)
  double encoder_sigma_rad = 1e-4;        // Gaussian noise on recorded angles
  double probe_sigma_m = 5e-5;            // the probe triggers this far (Gaussian) off the plane
  // Reads the scenario's options (every key optional, unknown keys are errors).
  static PlanarScenario FromOptions(const ScenarioOptions& options);
  nlohmann::json ToJson() const;
};

struct PlanarSimulation {
  RobotModel truth;
  std::vector<Plane> planes;          // initial values, as a user would know them
  std::vector<PlanarTouch> samples;   // measured (noisy) angles
  std::vector<PlanarTouch> held_out;  // true angles
  int attempts = 0;
  double position_sigma_m = 0;  // RMS of the true signed distance at the measured angles
};

PlanarSimulation SimulatePlanar(const RobotModel& nominal, const PlanarScenario& scenario, Reporter& reporter);
// Writes dataset.json, samples.csv, held_out.csv and truth.json into the folder.
void WritePlanarSimulation(const DatasetFolder& folder,
                           const RobotModel& nominal,
                           const PlanarScenario& scenario,
                           const PlanarSimulation& sim);

}  // namespace calib
