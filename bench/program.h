// What every bench program does before its own work, so that it reads jobs
// as `calib` does.
#pragma once

#include <gflags/gflags.h>

#include "calib/seeds/hand_eye_evaluation.h"

namespace calib::bench {

// Jobs with the hand-eye study's "evaluation" block load as under calib
// (calib/engine/job_blocks.h); then the flags are parsed, with `usage` (when
// given) as gflags' usage message.
inline void StartProgram(int* argc, char*** argv, const char* usage = nullptr) {
  RegisterHandEyeEvaluationJobBlock();
  if (usage) gflags::SetUsageMessage(usage);
  gflags::ParseCommandLineFlags(argc, argv, true);
}

}  // namespace calib::bench
