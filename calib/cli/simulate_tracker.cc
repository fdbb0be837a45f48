// `calib simulate --scenario tracker`: besides the options file, --poses
// measures given configurations instead of drawn ones (ScenarioOptions::poses_file).
#include "calib/cli/scenario_flags.h"

namespace calib::cli {
namespace {

ScenarioFlags TrackerFlags() {
  ScenarioFlags f;
  f.flags.push_back("poses");
  return f;
}

const bool kSimulateTrackerRegistered = RegisterScenarioFlags("tracker", TrackerFlags());

}  // namespace
}  // namespace calib::cli
