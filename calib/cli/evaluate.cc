// `calib evaluate MODEL.json DATASET.json... --out DIR`: a calibrated model
// scored on measurements it was not fitted to (each dataset's kind from its
// own file), the model held; --register fits set-up frames again first.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "calib/cli/cli_flags.h"
#include "calib/cli/cli_util.h"
#include "calib/cli/command.h"
#include "calib/engine/calibration_problem.h"
#include "calib/engine/job.h"
#include "calib/engine/parameters.h"
#include "calib/engine/solve.h"
#include "calib/report/output.h"
#include "datasets/dataset.h"
#include "datasets/io/json_reader.h"
#include "datasets/io/output_folder.h"
#include "datasets/io/robot_io.h"
#include "models/base/errors.h"
#include "models/base/plausible.h"
#include "models/base/quantity.h"

DEFINE_string(register,
              "",
              "evaluate: set-up frames to fit again before judging the model, comma-separated names or patterns "
              "as a job's free list (e.g. tracker: a tracker set up anew for a second campaign); the robot is held.");

namespace calib::cli {
namespace {

constexpr const char* kEvaluateUsage =
    "calib evaluate MODEL.json DATASET.json [DATASET.json...] --out DIR [--register FRAMES] [--quiet]";

// The dataset `path`, named after its folder; a name taken (a/data, b/data) or
// unusable gets the argument's position, so that every dataset stays an entry of its own.
calib::Dataset LoadNamedDataset(const std::string& path,
                                const std::vector<calib::Dataset>& loaded,
                                const calib::RobotModel& model,
                                calib::Reporter& reporter) {
  calib::DatasetSpec spec;
  spec.path = path;
  const auto taken = [&](const std::string& name) {
    return std::any_of(loaded.begin(), loaded.end(), [&](const calib::Dataset& d) { return d.spec.name == name; });
  };
  std::string base = std::filesystem::path(path).parent_path().filename().string();
  if (base.empty() || base == "." || base == ".." || !calib::plausible::NameProblem(base).empty()) base = "dataset";
  spec.name = base;
  for (int k = 2; taken(spec.name); ++k) spec.name = base + "_" + std::to_string(k);
  const nlohmann::json meta = calib::ReadJsonFile(spec.path);
  if (!meta.is_object() || !meta.contains("kind") || !meta["kind"].is_string()) {
    throw calib::InputError(path + ": kind: expected the dataset's kind (a string)");
  }
  spec.kind = meta["kind"];
  reporter.Progress("loading dataset '" + spec.name + "' (" + path + ")");
  return calib::LoadDataset(spec, model, reporter);
}

// --register: the set-up values of the frames it names made free, and guessed
// again; returns their names. A joint's value is refused: the model is what is judged.
std::vector<std::string> RegisterFrames(calib::CalibrationProblem* p, calib::Reporter& reporter) {
  const calib::RobotModel& model = *p->model;
  std::vector<std::string> registered;
  std::stringstream list(FLAGS_register);
  for (std::string pattern; std::getline(list, pattern, ',');) {
    const std::vector<calib::Coordinate> matches = calib::MatchParameters(p->layout, pattern);
    if (matches.empty()) {
      std::string frames;
      for (const calib::Frame& f : model.frames) frames += (frames.empty() ? "" : ", ") + f.name;
      throw calib::InputError("--register: '" + pattern + "' matches no frame of robot '" + model.name +
                              "' (its frames: " + frames + ")");
    }
    for (const calib::Coordinate& c : matches) {
      if (c.block < p->layout.num_model_blocks() && model.Block(c.block).kind == calib::ParameterBlock::kJoint) {
        throw calib::InputError("--register: " + c.name +
                                " is a value of the robot; evaluate re-fits set-up frames only (the model is what "
                                "it judges)");
      }
      p->parameters.free[c.block][c.index] = true;
      registered.push_back(c.name);
    }
  }
  calib::GuessInitialValues(p, reporter);
  return registered;
}

// Residuals far above the stated noise with set-up frames held: perhaps the set-up moved.
void WarnAboutSetup(const calib::CalibrationProblem& p, const calib::ModelEvaluation& e, calib::Reporter& reporter) {
  const calib::RobotModel& model = *p.model;
  std::string setup;
  for (size_t f = 0; f < model.frames.size(); ++f) {
    if (p.setup[model.TranslationBlock(static_cast<int>(f))])
      setup += (setup.empty() ? "" : ",") + model.frames[f].name;
  }
  if (setup.empty()) return;
  reporter.Warning("warning: the residuals are " +
                   std::to_string(static_cast<long long>(std::sqrt(e.variance_factor))) +
                   "x the stated noise: if the set-up moved since the fit (a tracker set up anew, a reflector "
                   "remounted), --register " +
                   setup + " fits it again before judging the model");
}

// The final lines: the model's error on the data, and what was written.
void PrintEvaluation(const calib::CalibrationProblem& p,
                     const calib::ModelEvaluation& e,
                     const std::vector<std::string>& registered,
                     calib::Reporter& reporter,
                     const std::filesystem::path& out) {
  const calib::ErrorStats& all = e.metrics.all;
  std::string line = p.model->name + " on " + std::to_string(all.count) + " samples: mean error " +
                     calib::Length(all.mean_m) + ", rms " + calib::Length(all.rms_m) + ", max " +
                     calib::Length(all.max_m);
  if (e.metrics.has_held_out) line += "; held-out vs truth " + calib::Length(e.metrics.held_out.mean_m);
  if (!registered.empty())
    line += "; " + std::to_string(registered.size()) + " set-up values fitted again (--register)";
  if (registered.empty() && e.noise_stated && e.variance_factor > 100) WarnAboutSetup(p, e, reporter);
  std::printf("%s; variance factor %s\nwrote %s/{evaluation.json,residuals.csv,report.md}\n",
              line.c_str(),
              calib::SignificantDigits(e.variance_factor).c_str(),
              out.c_str());
}

int EvaluateCommand(const std::vector<std::string>& args) {
  StderrReporter reporter;
  auto model = std::make_shared<calib::RobotModel>(calib::LoadRobotModel(args[0]));
  std::vector<calib::Dataset> datasets;
  for (size_t i = 1; i < args.size(); ++i) datasets.push_back(LoadNamedDataset(args[i], datasets, *model, reporter));
  calib::CalibrationProblem p = calib::MakeProblem(model, std::move(datasets));
  p.name = "evaluate";
  p.file = args[0];
  const std::vector<std::string> registered =
      FLAGS_register.empty() ? std::vector<std::string>() : RegisterFrames(&p, reporter);
  calib::OutputFolder out(FLAGS_out, "evaluate");
  const calib::ModelEvaluation e = calib::EvaluateModel(p, reporter);
  out.Write([&](const std::filesystem::path& dir) { calib::WriteEvaluationOutputs(p, e, args[0], dir); });
  PrintNotes(out.notes());
  PrintEvaluation(p, e, registered, reporter, out.path());
  return 0;
}

const bool kEvaluateRegistered = RegisterCommand(
    "evaluate",
    {kEvaluateUsage,
     "Score a (calibrated) robot model, e.g. a run's robot.json, on measurements it was not fitted to: "
     "each dataset's kind from its own file, the model held; a dataset's own unknowns (a closed loop's "
     "contact points) are fitted first. Writes DIR/evaluation.json (error statistics per dataset, held-out "
     "error against a simulated truth, variance factor), DIR/residuals.csv and DIR/report.md; prints the mean, rms "
     "and max error and the variance factor. --register "
     "tracker (names or patterns, comma-separated) fits those set-up frames again first, the robot held: data "
     "of another campaign, the tracker set up anew.",
     {"out", "quiet", "register"},
     EvaluateCommand,
     Arguments{2, 100000, "files (MODEL.json, then one or more DATASET.json)", {kOutFolder}}});

}  // namespace
}  // namespace calib::cli
