// What the run's result.json, its report and its writers share inside
// calib/report (not a public interface: see output.h).
#pragma once

#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "calib/report/output.h"

namespace calib {

nlohmann::json MetricsJson(const CalibrationProblem& problem, const Metrics& m);
// Standard deviation of each covariance parameter by name.
std::map<std::string, double> StdByName(const CovarianceReport& cov);

// A value in a display unit, a row of error statistics, the unit for a set of them.
std::string In(const DisplayUnit& u, double x);
std::vector<std::string> StatsRow(const std::string& name, const ErrorStats& s, const DisplayUnit& u);
DisplayUnit ErrorUnit(const std::vector<const ErrorStats*>& stats);

// The data of the report's plots, and sample errors in mm for them.
nlohmann::json PlotData(const Identifiability& id, const CovarianceReport& cov, nlohmann::json errors);
std::vector<double> Millimetres(std::vector<double> v);

// The samples farthest from the fit, in units of their stated noise (a table).
void AddWorstSamples(Report* r, const CalibrationProblem& job, const std::vector<SampleResidual>& residuals);

void WriteResidualsCsv(const CalibrationProblem& job,
                       const std::vector<SampleResidual>& residuals,
                       const std::filesystem::path& file);
// After a run: each sample's leverage and place (leverage.csv).
void WriteSamplesCsv(const CalibrationProblem& job, const RunFindings& findings, const std::filesystem::path& file);

}  // namespace calib
