#include "calib/analysis/settings_bench.h"

#include <ceres/ceres.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <functional>
#include <map>

#include "calib/analysis/analysis.h"
#include "calib/engine/assembly.h"
#include "calib/engine/solve.h"
#include "models/base/errors.h"
#include "models/base/interrupt.h"

namespace calib {
namespace {
bool SameLoss(const LossOptions& a, const LossOptions& b) {
  return a.type == b.type && (a.type == LossType::kNone || a.scale == b.scale);
}

ceres::Solver::Options CeresOptions(const CalibrationProblem& p, const BenchSetting& s) {
  SolverOptions solver = p.solver;
  solver.linear_solver = s.linear_solver;
  solver.trust_region_strategy = s.trust_region;
  solver.num_threads = s.threads;
  ceres::Solver::Options o = ToCeresOptions(solver);
  o.jacobi_scaling = s.jacobi_scaling;
  if (IsDense(s.linear_solver)) {
    o.dense_linear_algebra_library_type = s.backend == Backend::kLapack ? ceres::LAPACK : ceres::EIGEN;
  }
  if (IsSparse(s.linear_solver)) {
    o.sparse_linear_algebra_library_type =
        s.backend == Backend::kEigenSparse ? ceres::EIGEN_SPARSE : ceres::SUITE_SPARSE;
  }
  return o;
}

double Median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  const size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

// Ceres will not run a setting (e.g. a backend it was built without).
class SettingRefused : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct Solved {
  ceres::Solver::Summary summary;
  ParameterValues values;
};

Solved SolveOnce(const CalibrationProblem& p,
                 const ParameterSet& set,
                 const ParameterValues& start,
                 const BenchSetting& s) {
  Solved out;
  out.values = start;
  AssemblyOptions assembly_options;
  assembly_options.residuals.derivatives = s.derivatives;
  if (s.loss) assembly_options.residuals.loss = &*s.loss;
  assembly_options.threads = s.threads;
  Assembly assembly = Assemble(p, set, &out.values, assembly_options);
  const ceres::Solver::Options options = CeresOptions(p, s);
  std::string why;
  if (!options.IsValid(&why)) throw SettingRefused("Ceres refuses the setting: " + why);
  ceres::Solve(options, assembly.problem.get(), &out.summary);
  return out;
}

// Standard deviation of each coordinate at `at` (0 where unknown: fixed,
// dependent, or no covariance).
std::vector<double> CoordinateSigmas(const CalibrationProblem& p,
                                     const ParameterSet& set,
                                     const ParameterValues& at,
                                     const std::vector<Coordinate>& coords) {
  std::vector<double> sigma(coords.size(), 0.0);
  const Analysis a = AnalyzeAt(p, at, set);
  if (!a.covariance.ok) return sigma;
  std::map<std::string, double> by_name;
  for (size_t i = 0; i < a.covariance.parameters.size(); ++i) by_name[a.covariance.parameters[i]] = a.covariance.std[i];
  for (size_t c = 0; c < coords.size(); ++c) {
    const auto it = by_name.find(coords[c].name);
    if (it != by_name.end()) sigma[c] = it->second;
  }
  return sigma;
}

bool SameSolverSetting(const BenchSetting& a, const BenchSetting& b) {
  return a.linear_solver == b.linear_solver && a.backend == b.backend && a.trust_region == b.trust_region &&
         a.jacobi_scaling == b.jacobi_scaling && a.threads == b.threads && a.derivatives == b.derivatives &&
         a.loss.has_value() == b.loss.has_value() && (!a.loss || SameLoss(*a.loss, *b.loss));
}

// The reference with each solver dimension (linear solver and backend, trust
// region, Jacobi scaling, threads) set to its fastest agreeing value among
// the settings that differ from the reference in that dimension alone.
BenchSetting CombineWinners(const std::vector<BenchResult>& results) {
  const BenchResult& ref = results[0];
  BenchSetting out = ref.setting;
  if (!ref.agrees) return out;
  const std::vector<std::function<bool(const BenchSetting&)>> same = {
      [&](const BenchSetting& s) {
        return s.linear_solver == ref.setting.linear_solver && s.backend == ref.setting.backend;
      },
      [&](const BenchSetting& s) { return s.trust_region == ref.setting.trust_region; },
      [&](const BenchSetting& s) { return s.jacobi_scaling == ref.setting.jacobi_scaling; },
      [&](const BenchSetting& s) { return s.threads == ref.setting.threads; }};
  const std::vector<std::function<void(const BenchSetting&, BenchSetting*)>> take = {
      [](const BenchSetting& w, BenchSetting* o) {
        o->linear_solver = w.linear_solver;
        o->backend = w.backend;
      },
      [](const BenchSetting& w, BenchSetting* o) { o->trust_region = w.trust_region; },
      [](const BenchSetting& w, BenchSetting* o) { o->jacobi_scaling = w.jacobi_scaling; },
      [](const BenchSetting& w, BenchSetting* o) { o->threads = w.threads; }};
  for (size_t d = 0; d < same.size(); ++d) {
    const BenchResult* best = &ref;
    for (const BenchResult& r : results) {
      if (!r.agrees || r.setting.loss || r.setting.derivatives != ref.setting.derivatives) continue;
      bool only_d = !same[d](r.setting);
      for (size_t e = 0; e < same.size(); ++e) only_d = only_d && (e == d || same[e](r.setting));
      if (only_d && r.median_s < best->median_s) best = &r;
    }
    take[d](best->setting, &out);
  }
  out.name = "fastest of each: " + DescribeSetting(out, ref.setting);
  if (DescribeSetting(out, ref.setting) == "reference") out.name = "reference";
  return out;
}

// What timing every setting shares; the reference's solution is kept once
// it is timed.
struct BenchContext {
  const CalibrationProblem& p;
  const BenchOptions& options;
  const ParameterSet& set;
  const ParameterValues& start;
  std::vector<Coordinate> coords;
  ParameterValues reference_values;  // empty until the reference has run
  std::vector<double> sigma;         // per coordinate at the reference's solution; 0: unknown
};

// The solves after the warm-up ones.
std::vector<Solved> TimedRuns(const BenchContext& bench, const BenchSetting& s) {
  std::vector<Solved> runs;
  for (int i = 0; i < bench.options.warmup + bench.options.repeats; ++i) {
    ThrowIfInterrupted("the settings bench");
    Solved solved = SolveOnce(bench.p, bench.set, bench.start, s);
    if (i >= bench.options.warmup) runs.push_back(std::move(solved));
  }
  return runs;
}

// The times of `runs` into `r`, with the split of the time and the outcome
// of the run whose time is closest to the median; returns that run.
const Solved& RecordTimes(const std::vector<Solved>& runs, BenchResult* r) {
  for (const Solved& run : runs) r->times_s.push_back(run.summary.total_time_in_seconds);
  r->median_s = Median(r->times_s);
  r->min_s = *std::min_element(r->times_s.begin(), r->times_s.end());
  r->max_s = *std::max_element(r->times_s.begin(), r->times_s.end());
  const Solved* median_run = &runs[0];
  for (const Solved& run : runs) {
    if (std::abs(run.summary.total_time_in_seconds - r->median_s) <
        std::abs(median_run->summary.total_time_in_seconds - r->median_s)) {
      median_run = &run;
    }
  }
  static_cast<SolveSummary&>(*r) = Summarize(median_run->summary);
  return *median_run;
}

// How far `values` lie from the reference's solution over the free
// coordinates: in their units, and in sigmas where the reference has them.
void CompareWithReference(const BenchContext& bench, const ParameterValues& values, BenchResult* r) {
  const std::vector<double> x = CoordinateValues(bench.p.layout, values, bench.reference_values);
  const std::vector<double> x_ref = CoordinateValues(bench.p.layout, bench.reference_values, bench.reference_values);
  bool any_sigma = false;
  double in_sigma = 0;
  for (size_t c = 0; c < bench.coords.size(); ++c) {
    if (!bench.set.free[bench.coords[c].block][bench.coords[c].index]) continue;
    const double d = std::abs(x[c] - x_ref[c]);
    r->parameter_max_difference = std::max(r->parameter_max_difference, d);
    if (bench.sigma[c] > 0) {
      any_sigma = true;
      in_sigma = std::max(in_sigma, d / bench.sigma[c]);
    }
  }
  if (any_sigma) r->parameter_max_difference_sigma = in_sigma;
}

// The progress line of a setting that ran, headed by `head`.
std::string ResultLine(const char* head, const BenchResult& r) {
  char line[400];
  std::snprintf(line,
                sizeof line,
                "%s: median %.3f ms (%.3f-%.3f), %d iterations, cost %.9e, %s%s",
                head,
                r.median_s * 1e3,
                r.min_s * 1e3,
                r.max_s * 1e3,
                r.iterations,
                r.final_cost,
                r.termination.c_str(),
                !r.comparable ? " (another cost function)"
                : r.agrees    ? ""
                              : " (DISAGREES with the reference)");
  return line;
}

// Times setting k (of `of`, as the progress line shows it) into `results`,
// whose first is the reference (k == 0: this one).
void TimeSetting(BenchContext* bench,
                 const BenchSetting& setting,
                 int k,
                 const std::string& of,
                 Reporter& reporter,
                 std::vector<BenchResult>* results) {
  BenchResult r;
  r.setting = setting;
  const BenchSetting& s = r.setting;
  char head[240];
  std::snprintf(head, sizeof head, "bench [%d/%s] %s", k + 1, of.c_str(), s.name.c_str());
  r.comparable = true;
  if (s.loss) {
    for (const Dataset& d : bench->p.datasets) r.comparable = r.comparable && SameLoss(d.spec.loss, *s.loss);
  }
  try {
    const std::vector<Solved> runs = TimedRuns(*bench, s);
    const Solved& median_run = RecordTimes(runs, &r);
    if (k == 0) {
      bench->reference_values = median_run.values;
      bench->sigma = CoordinateSigmas(bench->p, bench->set, bench->reference_values, bench->coords);
    }
    if (!bench->reference_values.empty()) CompareWithReference(*bench, median_run.values, &r);
  } catch (const SettingRefused& e) {
    r.error = e.what();
  }
  if (r.error.empty()) {
    const BenchResult& ref = k == 0 ? r : (*results)[0];
    r.cost_relative_difference =
        std::abs(r.final_cost - ref.final_cost) / std::max(ref.final_cost, std::numeric_limits<double>::min());
    r.agrees =
        r.converged && ref.converged && r.comparable && r.cost_relative_difference <= bench->options.cost_tolerance;
    reporter.Progress(ResultLine(head, r));
  } else {
    reporter.Progress(std::string(head) + ": not run: " + r.error);
  }
  results->push_back(std::move(r));
}

// The index of the fastest setting that agrees with the reference, or -1.
int FastestAgreeing(const std::vector<BenchResult>& results) {
  int fastest = -1;
  for (int k = 0; k < static_cast<int>(results.size()); ++k) {
    const BenchResult& r = results[k];
    if (r.agrees && (fastest < 0 || r.median_s < results[fastest].median_s)) fastest = k;
  }
  return fastest;
}

}  // namespace

BenchReport RunSettingsBench(const CalibrationProblem& p, const BenchOptions& options, Reporter& reporter) {
  RequireEnoughResiduals(p, p.parameters);
  BenchReport report;
  report.job = p.name;
  report.repeats = options.repeats;
  report.warmup = options.warmup;
  report.cost_tolerance = options.cost_tolerance;
  const Identifiability before =
      AnalyzeIdentifiability(ComputeIdentificationJacobian(p, p.initial, p.parameters), p.parameters, p.analysis);
  const ParameterSet set = SolvedSet(p, before, &report.auto_fixed);
  const RunResult observed = Observe(p);
  report.num_residuals = observed.num_residuals;
  report.num_parameters = set.NumFree();
  const ParameterValues start = StartValues(p, set, observed.observed, 0);

  BenchContext bench{p, options, set, start, Coordinates(p.layout), {}, {}};
  const int n = static_cast<int>(options.settings.size());
  for (int k = 0; k < n; ++k) TimeSetting(&bench, options.settings[k], k, std::to_string(n), reporter, &report.results);
  if (options.combine_winners && !report.results.empty()) {
    const BenchSetting combined = CombineWinners(report.results);
    bool timed = false;
    for (const BenchResult& r : report.results) timed = timed || SameSolverSetting(r.setting, combined);
    if (!timed) TimeSetting(&bench, combined, n, std::to_string(n) + "+1", reporter, &report.results);
  }
  report.fastest_agreeing = FastestAgreeing(report.results);
  return report;
}

nlohmann::json ToJson(const BenchReport& report) {
  nlohmann::json results = nlohmann::json::array();
  for (const BenchResult& r : report.results) {
    nlohmann::json j = {{"setting", ToJson(r.setting)}};
    if (!r.error.empty()) {
      j["error"] = r.error;
    } else {
      j.update(StepsJson(r));
      j.update({{"times_s", r.times_s},
                {"median_s", r.median_s},
                {"min_s", r.min_s},
                {"max_s", r.max_s},
                {"preprocessor_s", r.preprocessor_s},
                {"residual_evaluation_s", r.residual_s},
                {"jacobian_evaluation_s", r.jacobian_s},
                {"message", r.message},
                {"converged", r.converged},
                {"comparable", r.comparable},
                {"cost_relative_difference", r.cost_relative_difference},
                {"parameter_max_difference", r.parameter_max_difference},
                {"parameter_max_difference_sigma", r.parameter_max_difference_sigma},
                {"agrees", r.agrees}});
    }
    results.push_back(j);
  }
  nlohmann::json j = {{"job", report.job},
                      {"num_residuals", report.num_residuals},
                      {"num_parameters", report.num_parameters},
                      {"repeats", report.repeats},
                      {"warmup", report.warmup},
                      {"cost_tolerance", report.cost_tolerance},
                      {"auto_fixed", report.auto_fixed},
                      {"results", results}};
  j["fastest_agreeing"] = report.fastest_agreeing >= 0 ? nlohmann::json(report.fastest_agreeing) : nlohmann::json();
  if (report.fastest_agreeing >= 0) {
    const BenchResult& f = report.results[report.fastest_agreeing];
    j["fastest"] = {{"name", f.setting.name},
                    {"median_s", f.median_s},
                    {"speedup_over_reference", report.results[0].median_s / f.median_s}};
  }
  return j;
}

}  // namespace calib
