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

// The flags of the scenarios driven by flags, besides --samples and
// --held_out (simulate_self_touch.cc, simulate_hand_eye.cc), in the order
// `calib simulate --help` lists them.
inline constexpr const char* kSelfTouchFlags[] = {"length_perturbation_m",
                                                  "angle_perturbation_deg",
                                                  "encoder_sigma_deg",
                                                  "activation_radius_m",
                                                  "contact_offset_m",
                                                  "outlier_fraction",
                                                  "touched_link",
                                                  "touching_frame"};
inline constexpr const char* kHandEyeFlags[] = {"compliance_factor", "stretch_factor"};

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

// Declares the flags of the registered scenario `scenario` (once: a second
// declaration is a programming error, std::logic_error). Returns true, so
// that it can initialise a static in the declaring file.
bool RegisterScenarioFlags(const std::string& scenario, ScenarioFlags flags);

}  // namespace calib::cli
