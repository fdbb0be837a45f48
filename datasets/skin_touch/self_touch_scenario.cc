// The "self_touch" scenario of `calib simulate` (seed 000): a perturbed iCub
// touches the skin of its own forearm with the other arm's index finger
// (datasets/skin_touch/self_touch_simulator.h). Its options are the
// simulator's, in SI units; `calib simulate --scenario self_touch` fills them
// from its flags, and RedrawSimulation from a dataset's recipe.
#include <cmath>
#include <cstdio>
#include <memory>

#include "datasets/io/json_reader.h"
#include "datasets/scenario.h"
#include "datasets/skin_touch/self_touch_simulator.h"
#include "models/base/errors.h"
#include "models/base/quantity.h"

namespace calib {
namespace {

SelfTouchOptions ReadOptions(const ScenarioOptions& o, const RobotModel& nominal) {
  SelfTouchOptions s;
  s.seed = o.seed;
  s.num_samples = o.samples.value_or(s.num_samples);
  s.num_held_out = o.held_out.value_or(s.num_held_out);
  if (s.num_samples < 1 || s.num_samples > SelfTouchOptions::kMaxSamples || s.num_held_out < 0 ||
      s.num_held_out > SelfTouchOptions::kMaxSamples) {
    throw InputError("self_touch scenario: samples must lie in [1, " + std::to_string(SelfTouchOptions::kMaxSamples) +
                     "] and held_out in [0, " + std::to_string(SelfTouchOptions::kMaxSamples) + "]");
  }
  JsonObject j(o.options, o.options_file, o.options_path);
  s.touched_link = j.String("touched_link", s.touched_link);
  s.touching_frame = j.String("touching_frame", s.touching_frame);
  s.length_perturbation_m = j.NumberIn("length_perturbation_m", s.length_perturbation_m, 0, 0.1, "m");
  s.angle_perturbation_rad = j.NumberIn("angle_perturbation_rad", s.angle_perturbation_rad, 0, 28 * M_PI / 180, "rad");
  s.encoder_sigma_rad = j.NumberIn("encoder_sigma_rad", s.encoder_sigma_rad, 0, 5 * M_PI / 180, "rad");
  s.activation_radius_m = j.NumberIn("activation_radius_m", s.activation_radius_m, 1e-6, 0.1, "m");
  s.contact_offset_m = j.NumberIn("contact_offset_m", s.contact_offset_m, 0, 0.1, "m");
  s.outlier_fraction = j.NumberIn("outlier_fraction", s.outlier_fraction, 0, 0.5, "");
  j.Finish();
  std::string error;
  if (!s.IsValid(nominal, &error)) {
    throw InputError((o.robot_file.empty() ? "robot '" + nominal.name + "'" : o.robot_file.string()) +
                     ": does not fit the self_touch scenario: " + error +
                     " (choose touched_link and touching_frame: calib simulate --touched_link, --touching_frame; or "
                     "another robot)");
  }
  return s;
}

SimulatedData Run(const RobotModel& nominal, const ScenarioOptions& options, Reporter& reporter) {
  if (!options.poses_file.empty()) {
    throw InputError("the self_touch scenario finds its own touch configurations: leave out --poses");
  }
  const SelfTouchOptions o = ReadOptions(options, nominal);
  reporter.Progress("simulating " + std::to_string(o.num_samples) + " + " + std::to_string(o.num_held_out) +
                    " self-touches on a perturbed " + nominal.name);
  auto sim = std::make_shared<SelfTouchSimulation>(SimulateSelfTouch(nominal, o, reporter));
  if (static_cast<int>(sim->samples.size()) < o.num_samples ||
      static_cast<int>(sim->held_out.size()) < o.num_held_out) {
    throw InputError("only " + std::to_string(sim->successes) + " of " +
                     std::to_string(o.num_samples + o.num_held_out) + " self-touches succeeded in " +
                     std::to_string(sim->attempts) +
                     " attempts: the fingertip rarely reaches the skin (another touched_link or touching_frame, or "
                     "fewer samples); nothing written");
  }
  char line[300];
  std::snprintf(line,
                sizeof line,
                "%d self-touches in %d attempts (success rate %.1f %%); position sigma %s",
                sim->successes,
                sim->attempts,
                100.0 * sim->successes / sim->attempts,
                Length(sim->position_sigma_m).c_str());
  return MakeSimulatedData(line, options, nominal, [sim, o](const DatasetFolder& folder, const RobotModel& model) {
    WriteSelfTouchDataset(folder, model, o, *sim);
  });
}

const bool kSelfTouchScenarioRegistered = RegisterScenario(
    "self_touch",
    {"seed 000: the iCub touches its left forearm's skin with its right index finger (the self-touch solver, noisy "
     "encoders, the activated taxels); options: touched_link, touching_frame, length_perturbation_m, "
     "angle_perturbation_rad, encoder_sigma_rad, activation_radius_m, contact_offset_m, outlier_fraction",
     "models/robots/icub_v1.json",
     Run});

}  // namespace
}  // namespace calib
