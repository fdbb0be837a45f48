// The in-memory calibration problem: the robot model (structure and nominal
// values), the datasets with their samples and noise, the parameter set, the
// perturbation of the starts and the solver options. A job file fills it
// (calib/engine/job.h); tests, benches, Monte Carlo studies and pose selection
// build it directly. The parameter store is the model's blocks followed by
// each dataset's own blocks (a plane per planar dataset, ...).
#pragma once

#include <cstdint>
#include <filesystem>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "calib/engine/analysis_options.h"
#include "calib/engine/parameters.h"
#include "calib/engine/solver_options.h"
#include "datasets/dataset.h"
#include "models/robot_model.h"
#include "problems/losses.h"

namespace calib {

// Seed eq. (4) perturbation of the initial values over several starts.
struct Perturbation {
  double fraction = 0.0;  // p: 0.1 for 10 %, 0.3 for 30 %
  int trials = 1;         // starts; each draws its own perturbation
  uint64_t seed = 1;
};

// The job's `split` or `cross_validation` (calib/analysis/validation.h).
enum class ValidationMethod { kNone, kSplit, kCrossValidation };
// "", split, cross_validation: the job's key
const NameTable<ValidationMethod>& ValidationMethodNames();

struct ValidationOptions {
  ValidationMethod method = ValidationMethod::kNone;
  double fraction = 0.2;  // split: share of each dataset held back, in (0, 1)
  int folds = 5;          // cross_validation: k >= 2
  uint64_t seed = 1;
  bool enabled() const { return method != ValidationMethod::kNone; }
};

// Where the user will command the robot (job key "workspace"): the
// configurations over which a run states every frame's accuracy. Drawn
// uniformly within the joint limits shrunk by `margin_rad` on each side,
// keeping only those that put `frame` inside the box [box_min, box_max] of
// the root frame (nominal model) when a frame is named; or read from `file`
// (a CSV with one column per joint variable, e.g. a plan's poses).
struct WorkspaceOptions {
  int configurations = 200;
  uint64_t seed = 1;
  double margin_rad = 0;
  std::string frame;
  std::vector<double> box_min, box_max;
  std::filesystem::path file;
};

struct CalibrationProblem {
  std::string name = "calibration";
  std::string description;
  std::filesystem::path file;        // the job file, for messages (may be empty)
  std::filesystem::path robot_file;  // may be empty
  std::shared_ptr<const RobotModel> model;
  std::vector<Dataset> datasets;
  ParameterLayout layout;      // model blocks, then each dataset's own
  std::vector<int> own_first;  // per dataset: its first own block in `layout`
  ParameterValues initial;     // every block's initial (nominal) value
  // Per layout block: a value of the measurement set-up (the job's own
  // frames, the frames at the ends of a dataset's measured path, the
  // datasets' own blocks) rather than of the robot. Where the data cannot
  // separate a robot value from a set-up value, the set-up value takes the
  // combination, so that no frame of the robot moves where the data cannot
  // see it (after the job's analysis.prefer).
  std::vector<bool> setup;
  // What the datasets guessed into `initial` (ProblemBuilder::GuessInitialValues), per line.
  std::vector<std::string> initial_guesses;
  ParameterSet parameters;     // what is free, bounds, priors
  std::vector<std::string> free_patterns;
  Perturbation perturbation;
  SolverOptions solver;
  AnalysisOptions analysis;
  bool auto_fix = false;  // fix the dependent values before solving
  // An implausible result (calib/analysis/plausibility.h) still exits 0 and
  // writes robot.urdf: the job's "accept_implausible".
  bool accept_implausible = false;
  ValidationOptions validation;
  WorkspaceOptions workspace;
  // Its configurations, made when the job is read (so that a bad workspace
  // is refused before the solve); empty: made when needed.
  std::vector<std::vector<double>> workspace_configurations;
  std::string workspace_source;
};

// The problem of `model` and `datasets`, nothing free yet: the layout with
// the datasets' own blocks, and the initial values. Own block names are
// prefixed by nothing: a kind names them (e.g. after its plane).
CalibrationProblem MakeProblem(std::shared_ptr<const RobotModel> model, std::vector<Dataset> datasets);

// The blocks dataset `d` reads, stored in `values`.
ConstBlocks DatasetView(const CalibrationProblem& problem, int d, const ParameterValues& values);
MutableBlocks DatasetView(const CalibrationProblem& problem, int d, ParameterValues* values);

// Marks frame `name`'s blocks as set-up (see CalibrationProblem::setup).
void MarkSetupFrame(CalibrationProblem* problem, int frame);

// A copy of the model carrying `values` (to save robot.json, run IK).
RobotModel ModelWithValues(const CalibrationProblem& problem, const ParameterValues& values);

// The simulated truth of every block, when the first dataset with a truth has
// one: the true model's values, each dataset's own true values where known
// (else their initial values).
std::optional<ParameterValues> TruthValues(const CalibrationProblem& problem);

// The configurations of the problem's workspace (WorkspaceOptions), and a
// line saying how they were made. Throws InputError naming the file for a
// workspace file that lacks a measured joint or holds one outside its limits,
// and for a box no draw reaches.
std::vector<std::vector<double>> WorkspaceConfigurations(const CalibrationProblem& problem, std::string* source);

// A name for messages: the job file, or the problem's name.
std::string WhereOf(const CalibrationProblem& problem);

}  // namespace calib
