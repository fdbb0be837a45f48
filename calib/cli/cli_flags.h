// Flags that several `calib` commands take. A flag of one command is defined
// in that command's file; these are defined once, in cli_flags.cc.
#pragma once

#include <gflags/gflags.h>

DECLARE_string(out);    // the output folder or file
DECLARE_bool(quiet);    // no progress on stderr
DECLARE_bool(plots);    // run, analyze, plan, bench: draw the report's plots
DECLARE_uint64(seed);   // simulate, montecarlo: the random seed
DECLARE_string(robot);  // simulate: the nominal robot; correct: the calibrated one
