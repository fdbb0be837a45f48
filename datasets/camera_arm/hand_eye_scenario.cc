// The "hand_eye" scenario of `calib simulate` (seed 002): the WAM arm places
// the cube on the seed's table grid, the stereo head senses it
// (datasets/camera_arm/hand_eye_simulator.h). Its options are the size of the
// true arm's non-geometric errors; `calib simulate --scenario hand_eye` fills
// them from its flags. The dataset records no recipe: scenario.json holds
// what the seed's test protocols rebuild the true system from.
#include <cstdio>
#include <memory>
#include <stdexcept>
#include <vector>

#include "datasets/camera_arm/hand_eye_simulator.h"
#include "datasets/io/json_reader.h"
#include "datasets/scenario.h"
#include "models/base/errors.h"

namespace calib {
namespace {

HandEyeScenario ReadOptions(const ScenarioOptions& o) {
  if (!o.poses_file.empty() || o.samples || o.held_out) {
    throw InputError(
        "the hand_eye scenario places the cube on its own grid: leave out --poses, --samples and "
        "--held_out");
  }
  HandEyeScenario s;
  s.seed = o.seed;
  JsonObject j(o.options, o.options_file, o.options_path);
  s.compliance_factor = j.NumberIn("compliance_factor", s.compliance_factor, 0, 100, "");
  s.stretch_factor = j.NumberIn("stretch_factor", s.stretch_factor, 0, 100, "");
  j.Finish();
  return s;
}

SimulatedData Run(const RobotModel& nominal, const ScenarioOptions& options, Reporter& /*reporter*/) {
  auto system = std::make_shared<HandEyeSystem>(nominal, ReadOptions(options));
  int attempts = 0;
  auto placements =
      std::make_shared<const std::vector<HandEyeSystem::Placement>>(system->CollectCalibration(&attempts));
  if (placements->empty()) {
    // Not bad input (the robot fits the scenario): a simulation that failed.
    throw std::runtime_error("no placement reachable and visible in " + std::to_string(attempts) +
                             " attempts; nothing written");
  }
  int top = 0;
  for (const auto& p : *placements) top += p.sample.grasp == "top";
  char line[200];
  std::snprintf(line,
                sizeof line,
                "%zu cube placements of %d grid positions x orientations (%d top-down, %zu side)",
                placements->size(),
                attempts,
                top,
                placements->size() - top);
  SimulatedData out;
  out.summary = line;
  const std::filesystem::path robot = options.robot_file;
  out.write = [system, placements, attempts, robot](const std::filesystem::path& dir,
                                                    const std::filesystem::path& final_dir) {
    WriteHandEyeDataset({dir, final_dir, robot}, *system, *placements, attempts);
  };
  return out;
}

Scenario HandEye() {
  Scenario s;
  s.description =
      "seed 002: the WAM arm places a cube at grid positions on a table (top-down and from three sides), the "
      "stereo head senses it; options: compliance_factor, stretch_factor";
  s.default_robot = "models/robots/arms_robot.json";
  s.run = Run;
  s.records_recipe = false;
  return s;
}

const bool kHandEyeScenarioRegistered = RegisterScenario("hand_eye", HandEye());

}  // namespace
}  // namespace calib
