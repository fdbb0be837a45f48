// What `calib bench` leaves in its output folder: bench.json (every setting's
// times, iterations, final cost and agreement with the reference),
// bench.md and bench.html (the table, the fastest agreeing setting, and a chart
// of the median and min-max times, plots/bench.svg).
#pragma once

#include <filesystem>

#include "calib/analysis/settings_bench.h"
#include "calib/report/report.h"

namespace calib {

Report BenchReportDocument(const BenchReport& bench, const std::string& chart);
// dir/bench.json, bench.md, bench.html and (with `plots`) plots/bench.svg.
void WriteBenchOutputs(const BenchReport& bench, const std::filesystem::path& dir, bool plots = true);

}  // namespace calib
