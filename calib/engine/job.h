// Calibration jobs from JSON: robot, datasets, free parameters, perturbation
// and trials, solver options, analysis options. A job fills a
// CalibrationProblem. Every key is documented in docs/formats.md and an
// unknown key is an error.
#pragma once

#include <filesystem>

#include "calib/engine/calibration_problem.h"
#include "models/base/reporter.h"

namespace calib {

class JsonObject;

// A "loss" object: {"type": none | huber | cauchy | soft_l1 | sum_of_norms,
// "scale": s}; throws InputError naming the file and key.
LossOptions ReadLoss(JsonObject obj);

// Loads the robot and every dataset (progress through `reporter`). The
// "evaluation" block is kept as it is: calib/seeds checks it.
CalibrationProblem LoadJob(const std::filesystem::path& file, Reporter& reporter);

}  // namespace calib
