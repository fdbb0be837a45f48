#include "calib/report/bench_report.h"

#include <cstdio>

#include "calib/report/svg.h"
#include "datasets/io/json_reader.h"
#include "models/base/format.h"

namespace calib {
namespace {

std::string Ms(double seconds) { return Fmt("%.3f", seconds * 1e3); }

std::string Agreement(const BenchResult& r, int k) {
  if (k == 0) return r.converged ? "reference" : "reference (did not converge)";
  if (!r.comparable) return "another cost function";
  if (!r.converged) return "no: " + r.termination;
  return r.agrees ? "yes" : "no";
}

}  // namespace

namespace {

// What was timed and how, and which setting is fastest among those that agree.
void AddBenchSummary(Report* report, const BenchReport& b) {
  char line[400];
  std::snprintf(
      line,
      sizeof line,
      "%d residuals, %d free parameters. Each setting solved %d times after %d warm-up solve(s) from the "
      "job's first start; times are Ceres' total time per solve. A setting agrees when it converges to "
      "the reference's final cost within a relative %.1e; parameter differences are in standard deviations of the "
      "identifiable parameters at the reference's solution.",
      b.num_residuals,
      b.num_parameters,
      b.repeats,
      b.warmup,
      b.cost_tolerance);
  report->Paragraph(line);
  if (!b.auto_fixed.empty()) {
    std::string fixed;
    for (const std::string& s : b.auto_fixed) fixed += " " + s;
    report->Paragraph("Dependent values fixed (identifiability.auto_fix):" + fixed + ".");
  }
  const BenchResult& ref = b.results[0];
  if (b.fastest_agreeing >= 0) {
    const BenchResult& f = b.results[b.fastest_agreeing];
    std::snprintf(line,
                  sizeof line,
                  "Fastest setting that agrees: %s, median %.3f ms, %.2fx the reference (%.3f ms).",
                  f.setting.name.c_str(),
                  f.median_s * 1e3,
                  ref.median_s / f.median_s,
                  ref.median_s * 1e3);
    report->Paragraph(line, true);
  } else {
    report->Paragraph("No setting converged to the reference's cost (the reference itself did not converge: " +
                         ref.termination + ", " + ref.message + ").",
                     true);
  }
}

// A row per setting: times, iterations, cost and agreement with the reference.
std::vector<std::vector<std::string>> SettingRows(const BenchReport& b) {
  const BenchResult& ref = b.results[0];
  std::vector<std::vector<std::string>> rows;
  for (size_t k = 0; k < b.results.size(); ++k) {
    const BenchResult& r = b.results[k];
    if (!r.error.empty()) {
      rows.push_back({r.setting.name, "not run", "", "", "", "", "", "", r.error, "", ""});
      continue;
    }
    rows.push_back({r.setting.name,
                    Ms(r.median_s),
                    Ms(r.min_s) + "–" + Ms(r.max_s),
                    Fmt("%.2f", r.median_s > 0 ? ref.median_s / r.median_s : 0),
                    Ms(r.jacobian_s),
                    Ms(r.linear_solver_s),
                    std::to_string(r.iterations),
                    Fmt("%.9e", r.final_cost),
                    Agreement(r, static_cast<int>(k)),
                    Fmt("%.1e", r.cost_relative_difference),
                    r.parameter_max_difference_sigma >= 0 ? Fmt("%.2g", r.parameter_max_difference_sigma) : "–"});
  }
  return rows;
}

}  // namespace

Report BenchReportDocument(const BenchReport& b, const std::string& chart) {
  Report report("Solver settings: " + b.job);
  AddBenchSummary(&report, b);
  const std::vector<std::vector<std::string>> rows = SettingRows(b);
  report.Heading(2, "Settings");
  report.Table({"setting",
                "median [ms]",
                "min–max [ms]",
                "speed vs reference",
                "Jacobian [ms]",
                "linear solver [ms]",
                "iterations",
                "final cost",
                "agrees",
                "relative cost difference",
                "max parameter difference [σ]"},
               rows);
  if (!chart.empty()) report.Image("bench", chart, "median and min-max solve time per setting");
  return report;
}

void WriteBenchOutputs(const BenchReport& b, const std::filesystem::path& dir, bool plots) {
  WriteJsonFile(dir / "bench.json", ToJson(b));
  std::string chart;
  if (plots) {
    std::vector<svg::RangeBar> bars;
    for (size_t k = 0; k < b.results.size(); ++k) {
      const BenchResult& r = b.results[k];
      if (!r.error.empty()) continue;
      bars.push_back(
          {r.setting.name, r.median_s * 1e3, r.min_s * 1e3, r.max_s * 1e3, static_cast<int>(k) == b.fastest_agreeing});
    }
    std::filesystem::create_directory(dir / "plots");
    chart = "plots/bench.svg";
    WriteTextFile(
        dir / chart,
        svg::RangeBars(
            "Solve time per setting (median, min–max; fastest agreeing marked)", "time per solve [ms]", bars, true));
  }
  const Report report = BenchReportDocument(b, chart);
  WriteTextFile(dir / "bench.md", report.Markdown());
  WriteTextFile(dir / "bench.html", report.Html(dir));
}

}  // namespace calib
