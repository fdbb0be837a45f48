// The files a run leaves in its output folder: result.json (numbers for
// programs), robot.json (the calibrated model) and report.md (for a person).
// Written into a temporary sibling folder that replaces DIR only when complete.
#pragma once

#include <filesystem>
#include <functional>

#include <nlohmann/json.hpp>

#include "calib/analysis.h"
#include "calib/report.h"
#include "calib/solve.h"

namespace calib {

nlohmann::json ResultJson(const Calibration& calibration, const AnalyzedRun& run);
// The report of a run (report.md and report.html) and of `calib analyze`.
Report RunReport(const Calibration& calibration, const AnalyzedRun& run, const ReportPlots& plots);
Report AnalysisReport(const Calibration& calibration, const Analysis& analysis, const ReportPlots& plots);
// DIR/result.json, robot.json, identifiability.json, report.md, report.html, plots/.
// `python`: interpreter for the plots (empty: the default search).
// `extra`: merged into result.json (e.g. "evaluation"); `files`: more files
// (name, JSON) written next to it (e.g. the kNN maps).
void WriteRunOutputs(const Calibration& calibration,
                     const AnalyzedRun& run,
                     const std::filesystem::path& out_dir,
                     const std::string& python = "",
                     const nlohmann::json& extra = nlohmann::json::object(),
                     const std::vector<std::pair<std::string, nlohmann::json>>& files = {});
// `calib analyze`: DIR/identifiability.json, report.md, report.html, plots/ at the job's initial values.
void WriteAnalysisOutputs(const Calibration& calibration,
                          const Analysis& analysis,
                          const std::filesystem::path& out_dir,
                          const std::string& python = "");

// Makes DIR.partial-XXXX next to `out_dir`, lets `write` fill it, then moves it
// to `out_dir` (replacing an older one). On any exception the partial folder is
// removed and the exception goes on.
void WriteFolderAtomically(const std::filesystem::path& out_dir,
                           const std::function<void(const std::filesystem::path&)>& write);

}  // namespace calib
