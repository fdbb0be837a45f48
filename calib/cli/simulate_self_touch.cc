// `calib simulate --scenario self_touch` (seed 000, the default): the
// registered self_touch scenario (datasets/skin_touch/self_touch_scenario.cc)
// with its options from these flags, in the units people give them.
#include <cmath>
#include <iterator>
#include <string>
#include <vector>

#include "calib/cli/cli_util.h"
#include "calib/cli/scenario_flags.h"
#include "datasets/skin_touch/self_touch_simulator.h"

DEFINE_double(length_perturbation_m, 0.002, "self_touch: the truth: each a, d moved by U[-x, x] [m].");
DEFINE_double(angle_perturbation_deg, 1.0, "self_touch: the truth: each alpha, offset moved by U[-x, x] [deg].");
DEFINE_double(encoder_sigma_deg, 0.1, "self_touch: Gaussian encoder noise on the recorded joint angles [deg].");
DEFINE_double(activation_radius_m, 0.008, "self_touch: taxels within this distance of the contact fire [m].");
DEFINE_double(contact_offset_m,
              0.004,
              "self_touch: the contact point: a taxel plus a uniform offset in a disc of this radius [m].");
DEFINE_double(outlier_fraction,
              0.0,
              "self_touch: fraction of calibration samples with a wrong contact (the taxels around another taxel "
              "2-6 cm away); their indices go into dataset.json's simulation.outliers.");
DEFINE_string(touched_link, "l_wrist_prosup", "self_touch: the joint whose frame carries the touched skin.");
DEFINE_string(touching_frame, "r_index_tip", "self_touch: the frame that touches (a fingertip).");

namespace calib::cli {
namespace {

nlohmann::json SelfTouchOptionsFromFlags() {
  RequireRange("samples", FLAGS_samples, 1, calib::SelfTouchOptions::kMaxSamples, "");
  RequireRange("held_out", FLAGS_held_out, 0, calib::SelfTouchOptions::kMaxSamples, "");
  RequireRange("length_perturbation_m", FLAGS_length_perturbation_m, 0, 0.1, "m");
  RequireRange("angle_perturbation_deg", FLAGS_angle_perturbation_deg, 0, 28, "deg");
  RequireRange("encoder_sigma_deg", FLAGS_encoder_sigma_deg, 0, 5, "deg");
  RequireRange("activation_radius_m", FLAGS_activation_radius_m, 1e-6, 0.1, "m");
  RequireRange("contact_offset_m", FLAGS_contact_offset_m, 0, 0.1, "m");
  RequireRange("outlier_fraction", FLAGS_outlier_fraction, 0, 0.5, "");
  return {{"touched_link", FLAGS_touched_link},
          {"touching_frame", FLAGS_touching_frame},
          {"length_perturbation_m", FLAGS_length_perturbation_m},
          {"angle_perturbation_rad", FLAGS_angle_perturbation_deg * M_PI / 180},
          {"encoder_sigma_rad", FLAGS_encoder_sigma_deg * M_PI / 180},
          {"activation_radius_m", FLAGS_activation_radius_m},
          {"contact_offset_m", FLAGS_contact_offset_m},
          {"outlier_fraction", FLAGS_outlier_fraction}};
}

// --samples and --held_out, then the flags of this file.
std::vector<std::string> SelfTouchFlagNames() {
  std::vector<std::string> flags = {"samples", "held_out"};
  flags.insert(flags.end(), std::begin(kSelfTouchFlags), std::end(kSelfTouchFlags));
  return flags;
}

const bool kSimulateSelfTouchRegistered =
    RegisterScenarioFlags("self_touch", {SelfTouchFlagNames(), SelfTouchOptionsFromFlags, /*counts=*/true});

}  // namespace
}  // namespace calib::cli
