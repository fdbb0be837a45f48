// The files a run leaves in its output folder: result.json (numbers for
// programs), robot.json (the calibrated model) and report.md (for a person).
// Written into a folder the caller provides (an OutputFolder's temporary, see
// datasets/io/output_folder.h), which replaces the older output only when complete.
#pragma once

#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "calib/analysis/analysis.h"
#include "calib/analysis/findings.h"
#include "calib/analysis/frame_accuracy.h"
#include "calib/analysis/plausibility.h"
#include "calib/analysis/region_bias.h"
#include "calib/analysis/validation.h"
#include "calib/engine/solve.h"
#include "calib/report/report.h"

namespace calib {

// A unit for a table of values, chosen from the largest magnitude it shows:
// lengths in µm below 1 mm, mm below 1 m, else m; angles in mrad below
// 0.01 rad, else degrees.
struct DisplayUnit {
  const char* name;
  double scale;        // value in the unit = scale * value in m or rad
  const char* format;  // printf format of a value in the unit
};
DisplayUnit LengthUnit(double largest_m);
DisplayUnit AngleUnit(double largest_rad);

nlohmann::json ResultJson(const CalibrationProblem& problem, const AnalyzedRun& run, const RunFindings& findings);
// The report of a run (report.md and report.html) and of `calib analyze`.
// `extra`: what the caller adds to result.json (a seed-002 "evaluation" gets
// its table).
Report RunReport(const CalibrationProblem& problem,
                 const AnalyzedRun& run,
                 const ReportPlots& plots,
                 const RunFindings& findings,
                 const nlohmann::json& extra = nlohmann::json::object());
Report AnalysisReport(const CalibrationProblem& problem, const Analysis& analysis, const ReportPlots& plots);
// What the console shows of a run's outputs.
struct RunOutputNotes {
  // An output that could not be written, and why; frames the data do not determine.
  std::vector<std::string> warnings;
  std::vector<std::string> frames;  // a line per frame: its accuracy
  PlausibilityCheck plausibility;   // not ok and not accepted: the run exits 1
};

// dir/result.json, robot.json, nominal_robot.json, identifiability.json,
// report.md, report.html, plots/ (robot.urdf for a URDF robot when the
// result is plausible or accepted). `extra`: merged into result.json (e.g.
// "evaluation"); `files`: more files (name, JSON) written next to it (e.g.
// the kNN maps).
RunOutputNotes WriteRunOutputs(const CalibrationProblem& problem,
                                         const AnalyzedRun& run,
                                         const std::filesystem::path& dir,
                                         const nlohmann::json& extra = nlohmann::json::object(),
                                         const std::vector<std::pair<std::string, nlohmann::json>>& files = {},
                                         bool plots = true,
                                         const ValidationResult* validation = nullptr);
// `calib analyze`: dir/identifiability.json, report.md, report.html, plots/ at the job's initial values.
void WriteAnalysisOutputs(const CalibrationProblem& problem,
                          const Analysis& analysis,
                          const std::filesystem::path& dir,
                          bool plots = true);

// `calib evaluate`: dir/evaluation.json, residuals.csv and report.md.
void WriteEvaluationOutputs(const CalibrationProblem& problem,
                            const ModelEvaluation& evaluation,
                            const std::filesystem::path& model_file,
                            const std::filesystem::path& dir);

}  // namespace calib
