#include "datasets/scenario.h"

#include "datasets/io/json_reader.h"
#include "models/base/errors.h"
#include "datasets/io/robot_io.h"
#include "models/base/registry.h"

namespace calib {
namespace {

Registry<Scenario> g_scenarios("simulation scenario");

}  // namespace

bool RegisterScenario(const std::string& name, Scenario scenario) { return g_scenarios.Add(name, std::move(scenario)); }

const Scenario* FindScenario(const std::string& name) { return g_scenarios.Find(name); }

std::vector<std::string> RegisteredScenarios() { return g_scenarios.Names(); }

SimulatedData RunScenario(const std::string& name,
                          const RobotModel& nominal,
                          const ScenarioOptions& options,
                          Reporter& reporter) {
  const Scenario* scenario = FindScenario(name);
  if (scenario == nullptr) throw InputError("no simulation scenario named '" + name + "'");
  SimulatedData data = scenario->run(nominal, options, reporter);
  if (!scenario->records_recipe) return data;
  nlohmann::json recipe = {{"scenario", name}, {"seed", options.seed}, {"options", options.options}};
  if (options.samples) recipe["samples"] = *options.samples;
  if (options.held_out) recipe["held_out"] = *options.held_out;
  // Absolute: the recipe is read from the dataset's folder, not from where this ran.
  if (!options.poses_file.empty()) recipe["poses"] = std::filesystem::absolute(options.poses_file).string();
  auto write = data.write;
  data.write = [write, recipe](const std::filesystem::path& dir, const std::filesystem::path& final_dir) {
    write(dir, final_dir);
    const std::filesystem::path file = dir / "dataset.json";
    nlohmann::json meta = ReadJsonFile(file);
    meta["simulation"]["recipe"] = recipe;
    WriteJsonFile(file, meta);
  };
  return data;
}

ScenarioOptions ReadRecipe(const std::filesystem::path& dataset_file, uint64_t seed, std::string* scenario) {
  const nlohmann::json meta = ReadJsonFile(dataset_file);
  if (!meta.is_object() || !meta.contains("simulation") || !meta["simulation"].is_object() ||
      !meta["simulation"].contains("recipe")) {
    throw InputError(dataset_file.string() +
                     ": simulation.recipe: the dataset does not say how it was simulated, so it cannot be drawn "
                     "again (a measured dataset, or one from an older calib simulate: simulate it again)");
  }
  JsonObject recipe(meta["simulation"]["recipe"], dataset_file.string(), "simulation.recipe");
  JsonObject top(meta, dataset_file.string(), "");
  ScenarioOptions o;
  *scenario = recipe.String("scenario");
  if (FindScenario(*scenario) == nullptr) recipe.Fail("scenario", "no simulation scenario named '" + *scenario + "'");
  o.seed = seed;
  recipe.Number("seed");  // the original draw's, replaced
  if (recipe.Has("samples")) o.samples = recipe.Int("samples", 1, 1000000);
  if (recipe.Has("held_out")) o.held_out = recipe.Int("held_out", 0, 1000000);
  if (recipe.Has("poses")) o.poses_file = dataset_file.parent_path() / recipe.String("poses");
  o.options = recipe.Raw("options");
  o.options_file = dataset_file.string();
  o.options_path = "simulation.recipe.options";
  recipe.Finish();
  o.robot_file = dataset_file.parent_path() / top.String("robot");
  return o;
}

SimulatedData RedrawSimulation(const std::filesystem::path& dataset_file, uint64_t seed, Reporter& reporter) {
  std::string name;
  const ScenarioOptions o = ReadRecipe(dataset_file, seed, &name);
  return RunScenario(name, LoadRobotModel(o.robot_file), o, reporter);
}

void CheckSampleCounts(const std::string& scenario, int samples, int held_out) {
  if (samples < 1 || samples > 100000 || held_out < 0 || held_out > 100000) {
    throw InputError(samples < 1 || samples > 100000
                         ? "--samples: " + scenario + " scenario: expected a number in [1, 100000], got " +
                               std::to_string(samples)
                         : "--held_out: " + scenario + " scenario: expected a number in [0, 100000], got " +
                               std::to_string(held_out));
  }
}

void DatasetFolder::WriteDataset(const RobotModel& truth, nlohmann::json meta) const {
  namespace fs = std::filesystem;
  SaveRobotModel(truth, dir / "truth.json");
  meta["robot"] = fs::relative(fs::absolute(robot_file), fs::absolute(final_dir)).string();
  meta["truth"] = "truth.json";
  WriteJsonFile(dir / "dataset.json", meta);
}

}  // namespace calib
