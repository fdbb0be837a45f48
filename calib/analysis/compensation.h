// Compensated joint targets: what to command so that the real robot (the
// calibrated model) puts a frame where it is wanted. The targets come as a
// CSV: joint targets recorded or planned with the nominal model (the wanted
// pose is where the nominal model puts the frame, position and orientation),
// or wanted positions x, y, z [m, root frame] (the joint columns, when given,
// the posture to stay near; else the middle of the limits). Each target is
// solved by inverse kinematics through the calibrated model (Ceres, the
// redundancy pulled towards the start, then polished without the pull).
#pragma once

#include <filesystem>
#include <string>

#include "models/robot_model.h"

namespace calib {

// When a compensation is suspect though reached: a joint moved by more than
// this to correct what a calibration corrects (millimetres: a fraction of a
// degree), or the pose at the taught or the compensated joints near a
// singularity (the pose Jacobian's smallest singular value below this
// fraction of its largest, orientation rows in metres through the robot's
// reach), where small errors need large joint motions.
struct CompensationLimits {
  double max_change_rad = 0.05;
  double min_conditioning = 0.01;
};

struct CompensationSummary {
  int targets = 0;
  int failed = 0;                   // IK residual above the tolerance, or a joint at its limit
  std::string failed_lines;         // their CSV lines, comma-separated
  int flagged = 0;                  // reached, but a large joint change or near a singularity
  std::string flagged_lines;        // their CSV lines, comma-separated
  double max_residual_m = 0;        // the IK's leftover position error
  double mean_uncompensated_m = 0;  // how far the real robot would miss with the nominal joints
};

// Writes `out`: the input columns, then `<variable>_compensated` for every
// joint of the path root -> `frame`, `uncompensated_error_m` (the calibrated
// model at the input joints against the wanted position; empty for x, y, z
// targets without joints), `residual_m` (the calibrated model at the
// compensated joints against it: the predicted residual), for pose targets
// `orientation_residual_rad`, `ok` (1, or 0 when the target is not
// reached within 1e-6 m / 1e-5 rad inside the limits), `max_change_rad` (the
// largest joint change from the taught target; empty for x, y, z targets
// without joints), `conditioning` (CompensationLimits, the lower of the
// taught and the compensated pose) and `flag` (large_change,
// near_singularity, or empty). Throws InputError naming file, line and column.
CompensationSummary CompensateTargets(const RobotModel& nominal,
                                      const RobotModel& calibrated,
                                      const std::string& frame,
                                      const std::filesystem::path& targets,
                                      const std::filesystem::path& out,
                                      const CompensationLimits& limits = {});

}  // namespace calib
