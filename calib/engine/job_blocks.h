// Blocks of a job file that belong to a command or a protocol rather than to
// the calibration problem: calib bench's "bench", the hand-eye study's
// "evaluation". Their owner registers them, with a check; the job reader
// accepts a registered block, runs its check once the problem is built (a bad
// block fails every command before any work) and keeps nothing of it. The
// owner reads its block from the job file when it needs it (JobBlock).
#pragma once

#include <functional>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "calib/engine/calibration_problem.h"

namespace calib {

// Throws InputError naming the job file and the block's fields.
using JobBlockCheck = std::function<void(const CalibrationProblem& problem, const nlohmann::json& block)>;

// Registers `key` (once; a second registration of the same key is a
// programming error and throws std::logic_error).
void RegisterJobBlock(const std::string& key, JobBlockCheck check);
std::vector<std::string> RegisteredJobBlocks();
// Runs the check of every registered block present in `job` (the job file's JSON).
void CheckJobBlocks(const CalibrationProblem& problem, const nlohmann::json& job);

// The block `key` of the problem's job file; null when the problem has no
// file or the file no such block.
nlohmann::json JobBlock(const CalibrationProblem& problem, const std::string& key);

}  // namespace calib
