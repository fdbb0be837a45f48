// Whether a run's result may be put on a robot: set-up values a robot cell
// cannot hold (a frame on the flange farther out than three times the
// robot's reach, one at the root beyond 100 m: a length in millimetres where
// metres belong), estimates beyond physical sense, and residuals far from
// the stated noise (a model misfit). Any of them makes `calib run` exit 1
// with the reasons and withhold robot.urdf, unless the job says
// "accept_implausible": true.
#pragma once

#include <string>
#include <utility>
#include <vector>

#include "calib/analysis/analysis.h"
#include "calib/engine/calibration_problem.h"

namespace calib {

struct PlausibilityCheck {
  std::vector<std::string> reasons;  // one sentence each
  bool accepted = false;             // the job's accept_implausible
  double reach_m = 0;                // the robot's reach bound the set-up is judged by
  bool ok() const { return reasons.empty(); }
};

// `implausible`: the estimates already judged implausible (coordinate name,
// why), e.g. RunFindings::implausible.
PlausibilityCheck CheckPlausibility(const CalibrationProblem& problem,
                                    const AnalyzedRun& run,
                                    const std::vector<std::pair<std::string, std::string>>& implausible);

}  // namespace calib
