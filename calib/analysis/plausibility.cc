#include "calib/analysis/plausibility.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "models/base/format.h"

namespace calib {
namespace {

// A tracker or camera farther than this from the robot's base is not in its cell (laser trackers
// measure to 40-80 m; a length in millimetres puts it kilometres away).
constexpr double kRootSetupLimitM = 100.0;
constexpr double kReachFactor = 3.0;       // a frame on a link farther out than this many reaches

// The set-up frames whose translation (at `values`) is beyond what a cell holds.
void CheckSetupFrames(const CalibrationProblem& p,
                      const ParameterValues& values,
                      const char* which,
                      double reach,
                      std::vector<std::string>* reasons) {
  const RobotModel& m = *p.model;
  for (size_t f = 0; f < m.frames.size(); ++f) {
    const int b = m.TranslationBlock(static_cast<int>(f));
    if (!p.setup[b]) continue;
    const std::vector<double>& t = values[b];
    const double norm = std::sqrt(t[0] * t[0] + t[1] * t[1] + t[2] * t[2]);
    const bool at_root = m.frames[f].parent_joint < 0;
    const double limit = at_root ? kRootSetupLimitM : kReachFactor * reach;
    if (!(norm <= limit)) {
      const std::string where = at_root ? "from the root" : "from its link '" + m.joints[m.frames[f].parent_joint].name + "'";
      reasons->push_back(std::string(which) + " set-up frame '" + m.frames[f].name + "' lies " + Fmt("%.4g", norm) +
                         " m " + where + ", beyond " + Fmt("%.3g", limit) + " m (" +
                         (at_root ? "more than a robot cell holds"
                                  : Fmt("%.0f", kReachFactor) + "x the robot's reach of " + Fmt("%.3g", reach) + " m") +
                         "): a length in millimetres where metres belong?");
    }
  }
}

}  // namespace

PlausibilityCheck CheckPlausibility(const CalibrationProblem& p,
                                    const AnalyzedRun& run,
                                    const std::vector<std::pair<std::string, std::string>>& implausible) {
  PlausibilityCheck out;
  out.accepted = p.accept_implausible;
  // The robot's own frames only: a set-up frame does not lengthen the robot.
  RobotModel robot = *p.model;
  robot.frames.clear();
  for (size_t f = 0; f < p.model->frames.size(); ++f) {
    if (!p.setup[p.model->TranslationBlock(static_cast<int>(f))]) robot.frames.push_back(p.model->frames[f]);
  }
  out.reach_m = RobotReach(robot);
  CheckSetupFrames(p, p.initial, "The job's", out.reach_m, &out.reasons);
  if (run.run.best >= 0) {
    // Only when the job's own values passed: else they say it already.
    if (out.reasons.empty()) {
      CheckSetupFrames(p, run.run.trials[run.run.best].final, "The calibrated", out.reach_m, &out.reasons);
    }
  }
  for (const auto& [name, note] : implausible) out.reasons.push_back("Implausible estimate: " + note);
  const CovarianceReport& cov = run.at_solution.covariance;
  if (cov.ok && !cov.scaled && run.run.best >= 0) {
    const int dof = std::max(0, run.run.num_residuals - static_cast<int>(cov.parameters.size()));
    const double vf = cov.variance_factor;
    if ((vf > 2.0 && dof >= 30) || (vf < 0.5 && dof >= 50)) {
      out.reasons.push_back("Variance factor " + Fmt("%.3g", vf) + " over " + std::to_string(dof) +
                            " degrees of freedom: the residuals are " + Fmt("%.2g", std::sqrt(vf)) +
                            "x the stated noise, which the model does not explain" +
                            (vf > 2.0 ? " (errors it lacks, noise stated too small, outliers or a wrong set-up)"
                                      : " (noise stated too large, or the model fits the noise)"));
    }
  }
  return out;
}

}  // namespace calib
