#include "calib/cli/cli_flags.h"

// Each description is written for every command that takes the flag; a
// command that means more by it says so in its own flag_help (command.h).
DEFINE_string(out,
              "",
              "The output folder: a new or empty folder, or an earlier output of calib (replaced only once the new one "
              "is complete).");
DEFINE_bool(quiet,
            false,
            "Print only errors and the final lines (the result and the \"wrote ...\" line): no progress, warnings, "
            "notes or detail lines (per-frame accuracy, a table the written files hold too). The warnings stay in "
            "the written files (result.json, report.md).");
DEFINE_bool(plots, true, "Draw the report's plots (SVG, in plots/ and inlined in report.html); --noplots: none.");
DEFINE_uint64(seed, 1, "The random seed.");
DEFINE_string(robot, "", "A robot model (robot.json or URDF).");
