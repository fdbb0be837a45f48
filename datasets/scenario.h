// Simulation scenarios that register themselves by name, so that
// `calib simulate --scenario NAME` runs a new one without touching the CLI.
// A scenario makes its data in memory first; files are written only when the
// simulation succeeded (into the output folder's temporary).
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "datasets/io/json_reader.h"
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

// What the scenarios measuring one frame against a reference frame (planar,
// tracker) read alike: the seed, samples and held_out (S's defaults kept when
// unset), and `frame`, `reference_frame` from the scenario's options; returns
// their reader for the scenario's own keys. S has those five members.
template <typename S>
JsonObject ReadFrameScenario(const ScenarioOptions& o, S* s) {
  s->seed = o.seed;
  if (o.samples) s->samples = *o.samples;
  if (o.held_out) s->held_out = *o.held_out;
  JsonObject j(o.options, o.options_file, o.options_path);
  s->frame = j.String("frame", s->frame);
  s->reference_frame = j.String("reference_frame", s->reference_frame);
  return j;
}

// The dataset.json keys those scenarios write alike: the kind, a description,
// the measured frame and its reference frame, and the two sample files.
template <typename S>
nlohmann::json FrameScenarioMetadata(const char* kind, const std::string& description, const S& s) {
  return {{"kind", kind},
          {"description", description},
          {"frame", s.frame},
          {"reference_frame", s.reference_frame},
          {"samples", "samples.csv"},
          {"held_out", "held_out.csv"}};
}

// Throws InputError naming the flag (--samples, else --held_out) and
// `scenario` when samples lies outside [1, 100000] or held_out outside
// [0, 100000].
void CheckSampleCounts(const std::string& scenario, int samples, int held_out);

// Where a scenario's dataset is written: into `dir`, which becomes
// `final_dir` (relative paths inside the dataset are taken from there);
// dataset.json names the nominal robot's `robot_file`.
struct DatasetFolder {
  std::filesystem::path dir, final_dir, robot_file;
  // Writes truth.json (the simulated true robot) and dataset.json: `meta`
  // with "robot" (robot_file relative to final_dir) and "truth" added.
  void WriteDataset(const RobotModel& truth, nlohmann::json meta) const;
};

// A simulation's result: `summary`, and a write that calls
// `write(folder, nominal)` with the folder of options.robot_file and a copy
// of `nominal` (`write` holds the simulation itself).
template <typename Write>
SimulatedData MakeSimulatedData(std::string summary,
                                const ScenarioOptions& options,
                                const RobotModel& nominal,
                                Write write) {
  SimulatedData out;
  out.summary = std::move(summary);
  auto model = std::make_shared<const RobotModel>(nominal);
  out.write = [write, robot = options.robot_file, model](const std::filesystem::path& dir,
                                                         const std::filesystem::path& final_dir) {
    write(DatasetFolder{dir, final_dir, robot}, *model);
  };
  return out;
}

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
