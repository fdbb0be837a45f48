// `calib simulate --out DIR --scenario NAME`: a dataset simulated by one of
// the scenarios the datasets library registers (datasets/scenario.h), its
// options from the scenario's own flags (scenario_flags.h) or --options.
#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <iterator>
#include <map>
#include <string>
#include <vector>

#include "calib/cli/cli_flags.h"
#include "calib/cli/cli_util.h"
#include "calib/cli/command.h"
#include "calib/cli/scenario_flags.h"
#include "datasets/dataset.h"
#include "datasets/io/json_reader.h"
#include "datasets/io/output_folder.h"
#include "datasets/io/robot_io.h"
#include "datasets/scenario.h"
#include "models/base/errors.h"
#include "models/base/registry.h"

DEFINE_string(
    scenario,
    "self_touch",
    "Simulation scenario: self_touch (the self-touch of Roncone et al. 2014), hand_eye (the JPL hand-eye study's cube "
    "placements), planar (plane touches), tracker (a laser tracker measuring a reflector on the flange) or "
    "closed_loop (contacts held while the arms move).");
DEFINE_string(options,
              "",
              "simulate: JSON file of a scenario's own options (planar, tracker, closed_loop; see docs/formats.md).");
DEFINE_string(poses,
              "",
              "simulate --scenario tracker: a CSV of joint configurations to measure (one column per joint variable, "
              "e.g. a plan's poses/poses_NNN.csv) instead of drawing --samples of them.");
DEFINE_int32(samples,
             300,
             "simulate: samples kept for calibration (self_touch: successful self-touches; the default holds for "
             "self_touch, the other scenarios take theirs from --options unless given).");
DEFINE_int32(held_out,
             200,
             "simulate: further samples kept for held-out evaluation (the default holds for self_touch, as "
             "--samples).");

namespace calib::cli {
namespace {

Registry<ScenarioFlags> g_declared("flags of scenario");

// The scenario's declared flags, or those every registered scenario takes.
const ScenarioFlags& FlagsOf(const std::string& scenario) {
  static const ScenarioFlags kGeneric;
  const ScenarioFlags* declared = g_declared.Find(scenario);
  return declared ? *declared : kGeneric;
}

}  // namespace

bool RegisterScenarioFlags(const std::string& scenario, ScenarioFlags flags) {
  return g_declared.Add(scenario, std::move(flags));
}

namespace {

constexpr const char* kSimulateUsage = "calib simulate --out DIR [--scenario NAME] [--robot FILE] [options]";

// An unknown --scenario, or the flags of another scenario, are refused rather
// than silently ignored.
void CheckScenarioFlags() {
  std::map<std::string, std::vector<std::string>> own;
  for (const std::string& name : calib::RegisteredScenarios()) own[name] = FlagsOf(name).flags;
  if (own.count(FLAGS_scenario) == 0) {
    std::string known;
    for (const auto& [name, flags] : own) known += (known.empty() ? "" : ", ") + name;
    throw calib::InputError("--scenario: unknown scenario '" + FLAGS_scenario + "' (known: " + known + ")");
  }
  const std::vector<std::string>& mine = own[FLAGS_scenario];
  for (const auto& [scenario, flags] : own) {
    for (const std::string& f : flags) {
      if (Given(f.c_str()) && std::find(mine.begin(), mine.end(), f) == mine.end()) {
        throw calib::InputError("--" + f + " applies to --scenario " + scenario + ", not to " + FLAGS_scenario +
                                " (see calib simulate --help)");
      }
    }
  }
}

// The generic flags and the scenario's `options` (named `options_file` in errors).
calib::ScenarioOptions ScenarioOptionsFromFlags(const calib::Scenario& scenario,
                                                const ScenarioFlags& declared,
                                                const nlohmann::json& options,
                                                const std::string& options_file) {
  calib::ScenarioOptions o;
  o.seed = FLAGS_seed;
  if (declared.counts || Given("samples")) o.samples = FLAGS_samples;
  if (declared.counts || Given("held_out")) o.held_out = FLAGS_held_out;
  o.options = options;
  o.options_file = options_file;
  if (!FLAGS_poses.empty()) {
    if (Given("samples")) throw calib::InputError("--poses: the poses file gives the samples; leave out --samples");
    o.poses_file = FLAGS_poses;
  }
  o.robot_file = FLAGS_robot.empty() ? BundledRobot(scenario.default_robot) : FLAGS_robot;
  return o;
}

int SimulateRegistered(const std::string& name,
                       const ScenarioFlags& declared,
                       const nlohmann::json& options,
                       const std::string& options_file) {
  const calib::Scenario& scenario = *calib::FindScenario(name);
  StderrReporter reporter;
  const calib::ScenarioOptions o = ScenarioOptionsFromFlags(scenario, declared, options, options_file);
  const calib::RobotModel nominal = calib::LoadRobotModel(o.robot_file);
  calib::OutputFolder out(FLAGS_out, "simulate", /*dataset=*/true);
  if (declared.announce) reporter.Progress("simulating scenario '" + name + "' on " + nominal.name);
  const calib::SimulatedData data = calib::RunScenario(name, nominal, o, reporter);
  out.Write([&](const std::filesystem::path& dir) {
    data.write(dir, out.path());
    calib::ReadBackDatasets(dir);
  });
  PrintNotes(out.notes());
  std::printf("%s; wrote %s\n", data.summary.c_str(), out.path().c_str());
  return 0;
}

int Simulate(const std::vector<std::string>& args) {
  if (const std::string problem = ArgumentProblem(args, {0, 0, "positional arguments (only flags)", {kOutFolder}});
      !problem.empty()) {
    return UsageError(problem, kSimulateUsage);
  }
  CheckScenarioFlags();
  const ScenarioFlags& declared = FlagsOf(FLAGS_scenario);
  if (declared.options) return SimulateRegistered(FLAGS_scenario, declared, declared.options(), "the flags");
  const nlohmann::json options = FLAGS_options.empty() ? nlohmann::json::object() : calib::ReadJsonFile(FLAGS_options);
  return SimulateRegistered(FLAGS_scenario, declared, options, FLAGS_options.empty() ? "--options" : FLAGS_options);
}

// Its flags, in the order --help lists them: the generic ones, those of the
// scenarios driven by flags, the files.
std::vector<const char*> SimulateFlags() {
  std::vector<const char*> flags = {"out", "quiet", "scenario", "robot", "samples", "held_out", "seed"};
  flags.insert(flags.end(), std::begin(kSelfTouchFlags), std::end(kSelfTouchFlags));
  flags.insert(flags.end(), std::begin(kHandEyeFlags), std::end(kHandEyeFlags));
  flags.insert(flags.end(), {"options", "poses"});
  return flags;
}

const bool kSimulateRegistered = RegisterCommand(
    "simulate",
    {kSimulateUsage,
     "Simulate a dataset from a true robot perturbed from the nominal one. --scenario "
     "self_touch (Roncone et al. 2014): the self-touch solver, noisy encoders and activated-taxel "
     "positions; hand_eye (the JPL hand-eye study): cube placements sensed by the stereo head; planar: a "
     "probe touching planes; tracker: a laser tracker measuring a reflector on the flange (with "
     "--poses FILE.csv, exactly those configurations, e.g. a plan's); closed_loop: contacts held "
     "while the arms move (the registered scenarios take their own options in --options FILE.json). "
     "Writes DIR/dataset.json, samples.csv, held_out.csv and truth.json.",
     SimulateFlags(),
     Simulate,
     std::nullopt,  // checks its arguments itself (the --scenario it names decides which)
     {{"robot",
       "The nominal robot model (default per scenario: models/robots/icub_v1.json for self_touch, "
       "arms_robot.json for hand_eye, ur5_probe.json for planar, ur5_tracker.json for tracker, "
       "icub_v1.json for closed_loop)."},
      {"seed", "The random seed of the simulation (truth, poses, noise)."}}});

}  // namespace
}  // namespace calib::cli
