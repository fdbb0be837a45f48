// How `calib simulate` fills a registered scenario's options
// (datasets/scenario.h). A scenario driven by flags of its own declares them,
// and how they become its options, in a file of its own here
// (simulate_self_touch.cc, simulate_hand_eye.cc); any other scenario takes
// --samples, --held_out and its options as --options FILE.json.
#pragma once

#include <gflags/gflags.h>

#include <functional>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

DECLARE_int32(samples);   // the samples a scenario keeps for calibration
DECLARE_int32(held_out);  // and for held-out evaluation

namespace calib::cli {

struct ScenarioFlags {
  // The flags that apply to the scenario; given with another scenario they are refused.
  std::vector<std::string> flags = {"samples", "held_out", "options"};
  // Its options from its flags, each checked (InputError naming the flag);
  // empty: read from --options FILE.json.
  std::function<nlohmann::json()> options;
  // --samples and --held_out passed always, their defaults too (else only when given).
  bool counts = false;
  // "simulating scenario 'NAME' on ROBOT" on stderr before the simulation
  // (hand_eye never printed it, and its stderr stays as it was).
  bool announce = true;
};

// Declares the flags of the registered scenario `scenario`. Returns true, so
// that it can initialise a static in the declaring file.
bool RegisterScenarioFlags(const std::string& scenario, ScenarioFlags flags);

}  // namespace calib::cli
