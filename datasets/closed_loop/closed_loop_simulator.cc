// The "closed_loop" scenario of `calib simulate`: the iCub holds a contact of
// its right index finger on its left forearm's skin while both arms move
// (datasets/skin_touch/self_touch_simulator.h, SimulateClosedLoop), for
// samples / configurations contacts. The dataset's groups start at the mean of
// the activated taxels (what the skin says); their true points are kept in
// contact_truth.
#include <cmath>
#include <cstdio>

#include "datasets/closed_loop/closed_loop_dataset.h"
#include "datasets/io/json_reader.h"
#include "datasets/io/robot_io.h"
#include "datasets/scenario.h"
#include "datasets/skin_touch/self_touch_simulator.h"
#include "models/base/errors.h"
#include "models/base/quantity.h"

namespace calib {
namespace {

struct Setup {
  SelfTouchOptions touch;
  ClosedLoopOptions loop;
  bool known_contacts = false;
};

Setup ReadSetup(const ScenarioOptions& o, const RobotModel& nominal) {
  Setup s;
  s.touch.seed = o.seed;
  const int samples = o.samples.value_or(300);
  s.touch.num_held_out = o.held_out.value_or(200);
  JsonObject j(o.options, o.options_file, o.options_path);
  s.loop.configurations = j.Int("configurations", s.loop.configurations, 1, 1000);
  s.loop.contact_sigma_m = j.NumberIn("contact_sigma_m", s.loop.contact_sigma_m, 0, 0.05, "m");
  s.known_contacts = j.Bool("known_contacts", false);
  s.touch.touched_link = j.String("touched_link", s.touch.touched_link);
  s.touch.touching_frame = j.String("touching_frame", s.touch.touching_frame);
  s.touch.length_perturbation_m = j.NumberIn("length_perturbation_m", s.touch.length_perturbation_m, 0, 0.1, "m");
  s.touch.angle_perturbation_rad = j.NumberIn("angle_perturbation_rad", s.touch.angle_perturbation_rad, 0, 0.5, "rad");
  s.touch.encoder_sigma_rad = j.NumberIn("encoder_sigma_rad", s.touch.encoder_sigma_rad, 0, 0.1, "rad");
  j.Finish();
  if (samples < 1 || samples > SelfTouchOptions::kMaxSamples) {
    throw InputError("closed_loop scenario: --samples must lie in [1, " +
                     std::to_string(SelfTouchOptions::kMaxSamples) + "]");
  }
  s.loop.groups = (samples + s.loop.configurations - 1) / s.loop.configurations;
  std::string error;
  if (!s.touch.IsValid(nominal, &error) || !s.loop.IsValid(&error)) {
    throw InputError("robot '" + nominal.name +
                     "' does not fit the closed_loop scenario, or its options are wrong: " + error);
  }
  return s;
}

void Write(const DatasetFolder& folder, const RobotModel& nominal, const Setup& s, const ClosedLoopSimulation& sim) {
  ClosedLoopDataset ds;
  ds.touched_link = s.touch.touched_link;
  ds.touching_frame = s.touch.touching_frame;
  for (size_t g = 0; g < sim.groups.size(); ++g) {
    char name[32];
    std::snprintf(name, sizeof name, "contact_%02zu", g + 1);
    ContactGroup group;
    group.name = name;
    group.point = sim.groups[g].taxel_mean;
    group.known = s.known_contacts;
    ds.groups.push_back(group);
    ds.contact_truth.push_back(sim.groups[g].contact);
    for (const std::vector<double>& q : sim.groups[g].q) ds.samples.push_back({q, static_cast<int>(g), 1.0});
  }
  WriteSampleCsv(folder.dir / "samples.csv",
                 nominal,
                 ClosedLoopColumns(ds.groups),
                 ds.samples,
                 "closed-loop contacts: joint angles in rad (recorded), the contact group held");
  std::vector<std::vector<std::string>> rows;
  for (const std::vector<double>& q : sim.held_out) {
    std::vector<std::string> row;
    AppendJointCells(q, &row);
    rows.push_back(std::move(row));
  }
  WriteCsv(folder.dir / "held_out.csv", JointHeader(nominal), rows, "held-out self-touch configurations (true angles)");
  nlohmann::json meta = ClosedLoopMetadata(ds);
  meta["description"] = "Simulated closed-loop contacts of " + nominal.name + " (a contact held while the arms move)";
  meta["samples"] = "samples.csv";
  meta["held_out"] = "held_out.csv";
  PutStatedSigma(&meta, "position_sigma_m", sim.position_sigma_m);
  meta["simulation"] = {{"scenario", "closed_loop"},
                        {"seed", s.touch.seed},
                        {"configurations", s.loop.configurations},
                        {"contact_sigma_m", s.loop.contact_sigma_m},
                        {"known_contacts", s.known_contacts},
                        {"truth_perturbation",
                         {{"length_m", s.touch.length_perturbation_m}, {"angle_rad", s.touch.angle_perturbation_rad}}},
                        {"encoder_sigma_rad", s.touch.encoder_sigma_rad},
                        {"attempts", sim.attempts}};
  folder.WriteDataset(sim.truth, meta);
}

SimulatedData Run(const RobotModel& nominal, const ScenarioOptions& options, Reporter& reporter) {
  const Setup s = ReadSetup(options, nominal);
  auto sim = std::make_shared<ClosedLoopSimulation>(SimulateClosedLoop(nominal, s.touch, s.loop, reporter));
  char line[300];
  std::snprintf(line,
                sizeof line,
                "%zu contacts held in %d configurations each, %zu held-out; %d IK attempts; sigma %s",
                sim->groups.size(),
                s.loop.configurations,
                sim->held_out.size(),
                sim->attempts,
                Length(sim->position_sigma_m).c_str());
  return MakeSimulatedData(line, options, nominal, [sim, s](const DatasetFolder& folder, const RobotModel& model) {
    Write(folder, model, s, *sim);
  });
}

const bool kClosedLoopSimulatorRegistered = RegisterScenario(
    "closed_loop",
    {"the iCub holds a contact (right index finger on the left forearm's skin) while its arms move; --samples "
     "contacts x configurations; options: configurations, contact_sigma_m, known_contacts, touched_link, "
     "touching_frame, length_perturbation_m, angle_perturbation_rad, encoder_sigma_rad",
     "models/robots/icub_v1.json",
     Run});

}  // namespace
}  // namespace calib
