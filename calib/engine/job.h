// Calibration jobs from JSON: robot, datasets, free parameters, perturbation
// and trials, solver options, analysis options. A job fills a
// CalibrationProblem. Every key is documented in docs/formats.md and an
// unknown key is an error.
#pragma once

#include <filesystem>
#include <functional>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include "calib/engine/calibration_problem.h"
#include "models/base/reporter.h"

namespace calib {

class JsonObject;

// A "loss" object: {"type": none | huber | cauchy | soft_l1 | sum_of_norms,
// "scale": s}; throws InputError naming the file and key.
LossOptions ReadLoss(JsonObject obj);

// Where a job's datasets come from: by default its "datasets" entries, loaded
// from their files. A study that makes its data in memory (calib plan
// simulates candidate poses) names its own key instead and makes the datasets
// from that key's value, for the job's robot (frames added).
struct JobDatasets {
  std::string key = "datasets";
  // Job keys that have no meaning for this source, refused by name with the
  // reason (checked in this order), not ignored.
  std::vector<std::pair<std::string, std::string>> refused;
  std::function<std::vector<Dataset>(JsonObject& top, const RobotModel& model, Reporter& reporter)> make;
  // By dataset name: another file to load instead of the entry's "path" (a
  // dataset drawn again from its simulator); a name the job lacks is an error.
  std::map<std::string, std::filesystem::path> replaced;
};

// Loads the robot and every dataset (progress through `reporter`). The
// "evaluation" block is kept as it is: calib/seeds checks it.
CalibrationProblem LoadJob(const std::filesystem::path& file, Reporter& reporter, const JobDatasets& datasets = {});

// Initial values the data give (a tracker's registration fitted to the
// nominal model's predictions), written into problem->initial where a model
// block is wholly free; each line also into problem->initial_guesses.
void GuessInitialValues(CalibrationProblem* problem, Reporter& reporter);

}  // namespace calib
