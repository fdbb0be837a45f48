// Simulation scenarios that register themselves by name, so that
// `calib simulate --scenario NAME` runs a new one without touching the CLI.
// A scenario makes its data in memory first; files are written only when the
// simulation succeeded (into the output folder's temporary).
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "models/base/reporter.h"
#include "models/robot_model.h"

namespace calib {

struct ScenarioOptions {
  uint64_t seed = 1;
  std::optional<int> samples;   // unset: the scenario's default
  std::optional<int> held_out;  // unset: the scenario's default
  // The scenario's own options (calib simulate --options FILE.json), read
  // strictly by the scenario; `options_file` names them in errors.
  nlohmann::json options = nlohmann::json::object();
  std::string options_file = "--options";
  std::string options_path;          // where in that file they are ("" when they are the whole file)
  std::filesystem::path robot_file;  // recorded in the dataset
  // The configurations to measure instead of drawing them (calib simulate
  // --poses FILE.csv: one column per joint variable, e.g. a plan's poses);
  // scenarios that cannot take them refuse it.
  std::filesystem::path poses_file;
};

struct SimulatedData {
  std::string summary;  // one line for the terminal
  // Writes the dataset into `dir`, which becomes `final_dir` (relative paths
  // inside the dataset are taken from there).
  std::function<void(const std::filesystem::path& dir, const std::filesystem::path& final_dir)> write;
};

struct Scenario {
  std::string description;
  std::filesystem::path default_robot;  // relative to the source tree's root
  // Throws InputError for options out of range or a robot that does not fit.
  std::function<SimulatedData(const RobotModel& nominal, const ScenarioOptions& options, Reporter& reporter)> run;
  // Whether RunScenario records the recipe in dataset.json. false: hand_eye,
  // whose dataset.json stays as it was before the scenario was registered
  // (its scenario.json holds what rebuilds the true system).
  bool records_recipe = true;
};

// Returns true so that it can initialise a static in the scenario's own file.
bool RegisterScenario(const std::string& name, Scenario scenario);
const Scenario* FindScenario(const std::string& name);
std::vector<std::string> RegisteredScenarios();

// Runs the registered scenario `name`; its dataset.json then records in
// "simulation"."recipe" how to draw it again ({scenario, seed, samples,
// held_out, options}: the scenario's options as given; not for a scenario
// with records_recipe false), which RedrawSimulation reads. Throws
// InputError for an unknown scenario.
SimulatedData RunScenario(const std::string& name,
                          const RobotModel& nominal,
                          const ScenarioOptions& options,
                          Reporter& reporter);

// Draws the dataset `dataset_file` (made by RunScenario) again with another
// seed: a new truth, new configurations, new noise, from the same scenario,
// options and nominal robot. Throws InputError naming the file when it does
// not record its recipe (a measured dataset, or one simulated before recipes
// were recorded), or the recipe's scenario is not registered.
SimulatedData RedrawSimulation(const std::filesystem::path& dataset_file, uint64_t seed, Reporter& reporter);

// The recipe's scenario name and options with `seed`, checked as
// RedrawSimulation does, without simulating anything.
ScenarioOptions ReadRecipe(const std::filesystem::path& dataset_file, uint64_t seed, std::string* scenario);

}  // namespace calib
