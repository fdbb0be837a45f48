#include "calib/cli/cli_flags.h"

DEFINE_string(out,
              "",
              "Output folder: a new or empty folder, or an earlier output of calib (replaced only once the new one is "
              "complete).");
DEFINE_bool(quiet, false, "No progress on stderr.");
DEFINE_bool(plots, true, "run, analyze, plan, bench: draw the report's plots (SVG, in plots/ and inlined in report.html).");
DEFINE_uint64(seed, 1, "Random seed of the simulation (truth, touches, noise).");
DEFINE_string(robot,
              "",
              "simulate: the nominal robot model (default per scenario: models/robots/icub_v1.json for self_touch, "
              "arms_robot.json for hand_eye, ur5_probe.json for planar, ur5_tracker.json for tracker, icub_v1.json for "
              "closed_loop); correct: the "
              "calibrated robot.json of a run.");
