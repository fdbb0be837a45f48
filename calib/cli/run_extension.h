// Seed protocols that add to `calib run` without `run` knowing them: each owns
// a job block (the hand-eye study's "evaluation"), reads it before the fit
// and, after a converged fit, adds to result.json's "extra" object, writes
// files of its own and prints its line (calib/cli/hand_eye_protocol.cc).
#pragma once

#include <functional>
#include <nlohmann/json.hpp>
#include <string>
#include <utility>
#include <vector>

#include "calib/engine/calibration_problem.h"
#include "models/base/reporter.h"

namespace calib::cli {

// What the extensions add to a run's outputs (calib::WriteRunOutputs).
struct RunAdditions {
  nlohmann::json extra = nlohmann::json::object();            // into result.json, one key per extension
  std::vector<std::pair<std::string, nlohmann::json>> files;  // further files of the run folder: name, content
};

// After a converged fit; `solution`: the values of the best start.
using AfterFit = std::function<void(const calib::CalibrationProblem& job,
                                    const calib::ParameterValues& solution,
                                    calib::Reporter& reporter,
                                    RunAdditions* additions)>;

struct RunExtension {
  // The job block that turns the extension on. `register_block` makes it a
  // block job files may hold (calib/engine/job_blocks.h) for every command,
  // `calib analyze` too; it runs when the extension registers.
  std::string block;
  std::function<void()> register_block;
  // Before the fit (and before the output folder is taken): reads and checks
  // the block, InputError when it is bad; returns what to do after the fit,
  // empty when the job has no such block.
  std::function<AfterFit(const calib::CalibrationProblem& job)> before_fit;
};

// Registers the extension and its job block (a second one for the same block
// is a programming error: std::logic_error). Returns true, so that it can
// initialise a static in the extension's own file.
bool RegisterRunExtension(RunExtension extension);

// Every extension's before_fit, in the order of their blocks' names: what the
// job's blocks ask to be done after the fit.
std::vector<AfterFit> PrepareRunExtensions(const calib::CalibrationProblem& job);

}  // namespace calib::cli
