// `calib simulate --scenario hand_eye` (seed 002): the registered hand_eye
// scenario (datasets/camera_arm/hand_eye_scenario.cc), the size of the true
// arm's non-geometric errors from these flags.
#include <iterator>

#include "calib/cli/cli_util.h"
#include "calib/cli/scenario_flags.h"

DEFINE_double(compliance_factor, 2.0, "hand_eye: size of the gravity compliance of the true arm (0: none).");
DEFINE_double(stretch_factor, 1.0, "hand_eye: size of the cable stretch of the true arm (0: none).");

namespace calib::cli {
namespace {

nlohmann::json HandEyeOptionsFromFlags() {
  RequireRange("compliance_factor", FLAGS_compliance_factor, 0, 100, "");
  RequireRange("stretch_factor", FLAGS_stretch_factor, 0, 100, "");
  return {{"compliance_factor", FLAGS_compliance_factor}, {"stretch_factor", FLAGS_stretch_factor}};
}

const bool kSimulateHandEyeRegistered = RegisterScenarioFlags("hand_eye",
                                                              {{std::begin(kHandEyeFlags), std::end(kHandEyeFlags)},
                                                               HandEyeOptionsFromFlags,
                                                               /*counts=*/false,
                                                               /*announce=*/false});

}  // namespace
}  // namespace calib::cli
