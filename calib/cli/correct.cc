// `calib correct`: a calibration applied to new data. --points: sensed points
// corrected by a seed-002 kNN map and/or a calibrated model
// (calib/seeds/correction.h); --targets: joint targets compensated through
// the calibrated model (calib/analysis/compensation.h).
#include <cstdio>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "calib/analysis/compensation.h"
#include "calib/cli/cli_flags.h"
#include "calib/cli/cli_util.h"
#include "calib/cli/command.h"
#include "calib/seeds/correction.h"
#include "datasets/io/input_files.h"
#include "datasets/io/json_reader.h"
#include "datasets/io/output_folder.h"
#include "datasets/io/robot_io.h"
#include "models/base/quantity.h"

DEFINE_string(points,
              "",
              "correct: CSV of sensed points to correct (x, y, z sensed with the nominal model, or raw measurements "
              "with --robot; grasp and yaw_rad optional).");
DEFINE_string(targets, "", "correct: CSV of joint targets taught with the nominal model, or of wanted x, y, z.");
DEFINE_string(nominal,
              "",
              "correct --targets: the nominal robot model (robot.json or URDF) the targets were taught with.");
DEFINE_string(frame, "", "correct --targets: the frame that must reach the targets (the tool, the flange).");
DEFINE_double(max_change_rad,
              0.05,
              "correct --targets: a compensation that moves a joint by more than this [rad] is flagged large_change.");
DEFINE_string(map, "", "correct --points: a kNN map written by a seed-002 run (knn_map.json or hybrid_map.json).");
DEFINE_string(camera_frame, "camera", "correct --points --robot: the frame the camera measurements are in.");
DEFINE_bool(overwrite, false, "correct: replace an existing --out file (never one of the inputs).");

namespace calib::cli {
namespace {

constexpr const char* kCorrectUsage =
    "calib correct --points FILE.csv --out OUT.csv [--map MAP.json] [--robot ROBOT.json] [--camera_frame FRAME] "
    "[--overwrite] [--quiet]  |  calib correct --targets FILE.csv --robot CALIBRATED --nominal NOMINAL --frame FRAME "
    "--out OUT.csv [--max_change_rad X] [--overwrite] [--quiet]";
constexpr const char* kTargetsUsage =
    "calib correct --targets FILE.csv --robot CALIBRATED --nominal NOMINAL --frame FRAME --out OUT.csv "
    "[--max_change_rad X] [--overwrite] [--quiet]";

// Targets not reached, or reached but suspect: what to check before commanding
// them (--quiet: the final line counts them; the output's columns ok and flag list them).
void WarnAboutTargets(const calib::CompensationSummary& s, const calib::CompensationLimits& limits) {
  if (Quiet()) return;
  if (s.failed > 0) {
    std::fprintf(stderr,
                 "WARNING: %d target(s) not reached (ok = 0 in the output; CSV lines %s): beyond a joint limit or "
                 "out of reach of the calibrated robot\n",
                 s.failed,
                 s.failed_lines.c_str());
  }
  if (s.flagged > 0) {
    std::fprintf(stderr,
                 "WARNING: %d target(s) reached but suspect (column flag; CSV lines %s): a joint moves by more than "
                 "%.3g rad (large_change) or the pose is near a singularity, conditioning below %.3g "
                 "(near_singularity), where a small error takes a large joint motion: check them before commanding\n",
                 s.flagged,
                 s.flagged_lines.c_str(),
                 limits.max_change_rad,
                 limits.min_conditioning);
  }
}

// `calib correct --targets`: compensated joint targets through the calibrated model.
int CompensateTargets() {
  std::string problem = ArgumentProblem({},
                                        {0,
                                         0,
                                         "positional arguments",
                                         {"--robot CALIBRATED (the calibrated robot.json)",
                                          "--nominal NOMINAL (the robot model the targets were taught with)",
                                          "--frame FRAME (the frame that must reach the targets)",
                                          "--out OUT.csv (the file to write)"}});
  if (problem.empty() && (!FLAGS_points.empty() || !FLAGS_map.empty())) {
    problem = std::string(!FLAGS_points.empty() ? "--points" : "--map") +
              " does not go with --targets (--targets compensates joint targets; --points corrects measured points)";
  }
  if (!problem.empty()) return UsageError(problem, kTargetsUsage);
  calib::CheckInputFile(FLAGS_targets);
  const calib::RobotModel calibrated = calib::LoadRobotModel(FLAGS_robot);
  const calib::RobotModel nominal = calib::LoadRobotModel(FLAGS_nominal);
  calib::OutputFile out(FLAGS_out, FLAGS_overwrite);
  RequireRange("max_change_rad", FLAGS_max_change_rad, 1e-6, 3.2, "rad");
  calib::CompensationLimits limits;
  limits.max_change_rad = FLAGS_max_change_rad;
  calib::CompensationSummary s;
  out.Write([&](const std::filesystem::path& file) {
    s = calib::CompensateTargets(nominal, calibrated, FLAGS_frame, FLAGS_targets, file, limits);
  });
  PrintNotes(out.notes());
  WarnAboutTargets(s, limits);
  std::string line = "compensated " + std::to_string(s.targets) + " targets of frame '" + FLAGS_frame + "' (" +
                     std::to_string(s.failed) + " not reached, " + std::to_string(s.flagged) +
                     " suspect); largest residual " + calib::Length(s.max_residual_m);
  if (s.mean_uncompensated_m > 0) {
    line += "; uncompensated, the robot would miss by " + calib::Length(s.mean_uncompensated_m) + " on average";
  }
  std::printf("%s; wrote %s\n", line.c_str(), out.path().c_str());
  return 0;
}

int Correct(const std::vector<std::string>& args) {
  if (!FLAGS_targets.empty()) {
    if (args.empty()) return CompensateTargets();
    return UsageError("--targets takes no positional arguments, got " + std::to_string(args.size()) + ": '" + args[0] +
                          (args.size() > 1 ? "', ..." : "'"),
                      kTargetsUsage);
  }
  std::string problem = ArgumentProblem(args,
                                        {0,
                                         0,
                                         "positional arguments (only flags)",
                                         {"--points FILE.csv (the points to correct; or --targets FILE.csv, the "
                                          "joint targets to compensate)",
                                          "--out OUT.csv (the file to write)"}});
  if (!problem.empty()) return UsageError(problem, kCorrectUsage);
  calib::CheckInputFile(FLAGS_points);
  calib::CorrectionInputs in;
  in.camera_frame = FLAGS_camera_frame;
  if (!FLAGS_map.empty()) {
    in.map = std::make_unique<calib::KnnMap>(calib::KnnMap::FromJson(calib::ReadJsonFile(FLAGS_map), FLAGS_map));
  }
  if (!FLAGS_robot.empty()) in.robot = std::make_unique<calib::RobotModel>(calib::LoadRobotModel(FLAGS_robot));
  calib::OutputFile out(FLAGS_out, FLAGS_overwrite);
  int n = 0;
  out.Write([&](const std::filesystem::path& file) { n = calib::CorrectPoints(in, FLAGS_points, file); });
  PrintNotes(out.notes());
  std::printf("corrected %d points (%s); wrote %s\n",
              n,
              in.map && in.robot ? "calibrated model, then kNN map"
              : in.map           ? "kNN map"
                                 : "calibrated model",
              out.path().c_str());
  return 0;
}

const bool kCorrectRegistered = RegisterCommand(
    "correct",
    {kCorrectUsage,
     "Apply a seed-002 calibration to new sensed points (objects, obstacles): --map applies a kNN "
     "map (knn_map.json of a run) to positions x, y, z sensed with the nominal model; --robot "
     "(a calibrated robot.json) turns raw measurements (neck angles, camera_x, camera_y, "
     "camera_z) into root-frame positions; both give the hybrid (use hybrid_map.json). Columns "
     "grasp (top | side) and yaw_rad give the wrist orientation. Writes the input columns plus "
     "corrected_x, corrected_y, corrected_z. An existing OUT.csv is replaced only with --overwrite, "
     "and never when it is one of the inputs. With --targets FILE.csv --robot CALIBRATED --nominal NOMINAL "
     "--frame FRAME: compensated joint targets, what to command so that the real robot puts FRAME where "
     "the nominal model would (joint columns, taught with the nominal model: position and orientation) "
     "or at x, y, z (root frame, position only; joint columns then give the posture to stay near), by "
     "inverse kinematics through the calibrated model; adds <joint>_compensated, "
     "uncompensated_error_m, residual_m (the predicted residual), orientation_residual_rad, ok "
     "(0: not reached within the limits, also listed in a warning), max_change_rad, conditioning and flag "
     "(large_change beyond --max_change_rad, default 0.05; near_singularity below 0.01), listed in a warning.",
     {"out",
      "quiet",
      "points",
      "map",
      "robot",
      "camera_frame",
      "overwrite",
      "targets",
      "nominal",
      "frame",
      "max_change_rad"},
     Correct,
     std::nullopt,  // its two forms check their own arguments
     {{"out", "The CSV file to write (an existing one replaced only with --overwrite, never one of the inputs)."},
      {"robot",
       "The calibrated robot.json of a run: --points turns raw measurements into root-frame positions through it; "
       "--targets compensates the targets through it."}}});

}  // namespace
}  // namespace calib::cli
