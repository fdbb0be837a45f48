#include "calib/analysis/settings_bench.h"

#include <ceres/ceres.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "calib/analysis/analysis.h"
#include "calib/engine/assembly.h"
#include "calib/engine/job.h"
#include "calib/engine/solve.h"
#include "datasets/io/json_reader.h"
#include "models/base/errors.h"
#include "models/base/interrupt.h"

namespace calib {
namespace {

const std::vector<std::string> kLinearSolvers = {"dense_qr",
                                                 "dense_normal_cholesky",
                                                 "sparse_normal_cholesky",
                                                 "dense_schur",
                                                 "sparse_schur",
                                                 "iterative_schur",
                                                 "cgnr"};
const std::vector<std::string> kTrustRegions = {"levenberg_marquardt", "dogleg_traditional", "dogleg_subspace"};
const std::vector<std::string> kDerivatives = {"chain_rule", "chain_autodiff", "numeric"};
const std::vector<std::string> kDenseBackends = {"eigen", "lapack"};
const std::vector<std::string> kSparseBackends = {"suite_sparse", "eigen_sparse"};

bool IsDense(const std::string& s) { return s == "dense_qr" || s == "dense_normal_cholesky" || s == "dense_schur"; }
bool IsSparse(const std::string& s) { return s == "sparse_normal_cholesky" || s == "sparse_schur"; }

// The backends a linear solver runs on (none for the iterative ones).
std::vector<std::string> Backends(const std::string& solver,
                                  const std::vector<std::string>& dense,
                                  const std::vector<std::string>& sparse) {
  if (IsDense(solver)) return dense;
  if (IsSparse(solver)) return sparse;
  return {""};
}

std::string DefaultBackend(const std::string& solver) {
  return IsDense(solver) ? "eigen" : IsSparse(solver) ? "suite_sparse" : "";
}

bool SameLoss(const LossOptions& a, const LossOptions& b) {
  return a.type == b.type && (a.type == "none" || a.scale == b.scale);
}

std::string LossName(const LossOptions& l) {
  if (l.type == "none") return "none";
  char s[80];
  std::snprintf(s, sizeof s, "%s(%g)", l.type.c_str(), l.scale);
  return s;
}

// Parameter blocks that Schur elimination can remove: the datasets' own
// blocks (a plane, a camera), when some are free.
bool HasEliminableBlocks(const CalibrationProblem& p) {
  for (int b = p.layout.num_model_blocks(); b < p.layout.size(); ++b) {
    if (p.parameters.AnyFree(b)) return true;
  }
  return false;
}

std::vector<std::string> ChoiceList(JsonObject& obj, const std::string& key, const std::vector<std::string>& choices) {
  const std::vector<std::string> values = obj.Strings(key);
  if (values.empty()) obj.Fail(key, "expected at least one value");
  for (const std::string& v : values) {
    if (std::find(choices.begin(), choices.end(), v) == choices.end()) {
      std::string list;
      for (const std::string& c : choices) list += (list.empty() ? "" : ", ") + c;
      obj.Fail(key, "unknown value '" + v + "' (expected one of " + list + ")");
    }
  }
  return values;
}

std::vector<bool> BoolList(JsonObject& obj, const std::string& key) {
  const nlohmann::json& v = obj.Raw(key);
  if (!v.is_array() || v.empty()) obj.Fail(key, "expected a non-empty array of true/false, got " + Describe(v));
  std::vector<bool> out;
  for (const nlohmann::json& e : v) {
    if (!e.is_boolean()) obj.Fail(key, "expected true or false, got " + Describe(e));
    out.push_back(e.get<bool>());
  }
  return out;
}

std::vector<int> ThreadList(JsonObject& obj, const std::string& key) {
  const nlohmann::json& v = obj.Raw(key);
  if (!v.is_array() || v.empty()) obj.Fail(key, "expected a non-empty array of thread counts, got " + Describe(v));
  std::vector<int> out;
  for (const nlohmann::json& e : v) {
    if (!e.is_number_integer() || e.get<long long>() < 1 || e.get<long long>() > 256) {
      obj.Fail(key, "expected integers in [1, 256], got " + Describe(e));
    }
    out.push_back(e.get<int>());
  }
  return out;
}

// Every value of each dimension; the reference's value first.
struct Dimensions {
  std::vector<std::pair<std::string, std::string>> linear;  // (solver, backend)
  std::vector<std::string> trust_region;
  std::vector<bool> jacobi;
  std::vector<int> threads;
  std::vector<std::optional<LossOptions>> loss;
  std::vector<std::string> derivatives;
};

template <typename T>
void PutFirst(const T& reference, std::vector<T>* values) {
  values->erase(std::remove(values->begin(), values->end(), reference), values->end());
  values->insert(values->begin(), reference);
}

std::string Describe(const BenchSetting& s, const BenchSetting& ref) {
  std::string name;
  auto add = [&](const std::string& part) { name += (name.empty() ? "" : ", ") + part; };
  if (s.linear_solver != ref.linear_solver || s.backend != ref.backend) {
    add(s.linear_solver + (s.backend.empty() ? "" : " (" + s.backend + ")"));
  }
  if (s.trust_region != ref.trust_region) add(s.trust_region);
  if (s.jacobi_scaling != ref.jacobi_scaling) add(s.jacobi_scaling ? "jacobi scaling" : "no jacobi scaling");
  if (s.threads != ref.threads) add(std::to_string(s.threads) + " threads");
  if (s.loss) add("loss " + LossName(*s.loss));
  if (s.derivatives != ref.derivatives) add(s.derivatives + " derivatives");
  return name.empty() ? "reference" : name;
}

ceres::Solver::Options CeresOptions(const CalibrationProblem& p, const BenchSetting& s) {
  SolverOptions solver = p.solver;
  solver.linear_solver = s.linear_solver;
  solver.trust_region_strategy = s.trust_region == "levenberg_marquardt" ? "levenberg_marquardt" : "dogleg";
  solver.num_threads = s.threads;
  ceres::Solver::Options o = ToCeresOptions(solver);
  o.dogleg_type = s.trust_region == "dogleg_subspace" ? ceres::SUBSPACE_DOGLEG : ceres::TRADITIONAL_DOGLEG;
  o.jacobi_scaling = s.jacobi_scaling;
  if (IsDense(s.linear_solver)) {
    o.dense_linear_algebra_library_type = s.backend == "lapack" ? ceres::LAPACK : ceres::EIGEN;
  }
  if (IsSparse(s.linear_solver)) {
    o.sparse_linear_algebra_library_type = s.backend == "eigen_sparse" ? ceres::EIGEN_SPARSE : ceres::SUITE_SPARSE;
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
  assembly_options.residuals.numeric_derivatives = s.derivatives == "numeric";
  assembly_options.residuals.chain_autodiff = s.derivatives == "chain_autodiff";
  if (s.loss) assembly_options.residuals.loss = &*s.loss;
  Assembly assembly = Assemble(p, set, &out.values, assembly_options);
  const ceres::Solver::Options options = CeresOptions(p, s);
  std::string why;
  if (!options.IsValid(&why)) throw SettingRefused("Ceres refuses the setting: " + why);
  ceres::Solve(options, assembly.problem.get(), &out.summary);
  return out;
}

}  // namespace

BenchSetting ReferenceSetting(const CalibrationProblem& p) {
  BenchSetting s;
  s.name = "reference";
  s.linear_solver = p.solver.linear_solver;
  s.backend = DefaultBackend(s.linear_solver);
  s.trust_region = p.solver.trust_region_strategy == "dogleg" ? "dogleg_traditional" : "levenberg_marquardt";
  s.jacobi_scaling = true;
  s.threads = p.solver.num_threads;
  s.derivatives = "chain_rule";
  return s;
}

BenchOptions ReadBenchOptions(const CalibrationProblem& p,
                              const nlohmann::json& block,
                              const std::string& file,
                              const std::string& path) {
  const BenchSetting ref = ReferenceSetting(p);
  BenchOptions options;
  Dimensions all, listed;  // all: the one-at-a-time defaults; listed: what the block names
  std::vector<std::string> dense = kDenseBackends, sparse = kSparseBackends;
  std::string combine = "one_at_a_time";
  std::vector<std::string> solvers = {"dense_qr", "dense_normal_cholesky", "sparse_normal_cholesky", "cgnr"};
  if (HasEliminableBlocks(p)) {
    for (const char* s : {"dense_schur", "sparse_schur", "iterative_schur"}) solvers.push_back(s);
  }
  all.trust_region = kTrustRegions;
  all.jacobi = {true, false};
  all.threads = {1, 2};
  all.derivatives = kDerivatives;
  all.loss = {std::nullopt};
  {
    LossOptions huber;
    huber.type = "huber";
    all.loss.push_back(huber);
  }
  bool has_linear = false, has_tr = false, has_jacobi = false, has_threads = false, has_loss = false,
       has_derivatives = false;
  if (!block.is_null()) {
    JsonObject obj(block, file, path);
    obj.CheckKeys({"combine",
                   "repeats",
                   "warmup",
                   "cost_tolerance",
                   "linear_solver",
                   "dense_backend",
                   "sparse_backend",
                   "trust_region",
                   "jacobi_scaling",
                   "threads",
                   "loss",
                   "derivatives"});
    combine = obj.Choice("combine", combine, {"one_at_a_time", "product"});
    options.repeats = obj.Int("repeats", options.repeats, 1, 1000);
    options.warmup = obj.Int("warmup", options.warmup, 0, 100);
    options.cost_tolerance = obj.Positive("cost_tolerance", options.cost_tolerance, 1, "");
    if ((has_linear = obj.Has("linear_solver"))) solvers = ChoiceList(obj, "linear_solver", kLinearSolvers);
    if (obj.Has("dense_backend")) dense = ChoiceList(obj, "dense_backend", kDenseBackends);
    if (obj.Has("sparse_backend")) sparse = ChoiceList(obj, "sparse_backend", kSparseBackends);
    has_linear = has_linear || obj.Has("dense_backend") || obj.Has("sparse_backend");
    if ((has_tr = obj.Has("trust_region"))) all.trust_region = ChoiceList(obj, "trust_region", kTrustRegions);
    if ((has_jacobi = obj.Has("jacobi_scaling"))) all.jacobi = BoolList(obj, "jacobi_scaling");
    if ((has_threads = obj.Has("threads"))) all.threads = ThreadList(obj, "threads");
    if ((has_derivatives = obj.Has("derivatives"))) all.derivatives = ChoiceList(obj, "derivatives", kDerivatives);
    if ((has_loss = obj.Has("loss"))) {
      all.loss = {std::nullopt};
      for (JsonObject& l : obj.Objects("loss")) all.loss.push_back(ReadLoss(l));
    }
    obj.Finish();
  }
  for (const std::string& s : solvers) {
    for (const std::string& b : Backends(s, dense, sparse)) all.linear.push_back({s, b});
  }
  if (combine == "one_at_a_time") {
    // The reference's value first; the others are varied around it.
    PutFirst({ref.linear_solver, ref.backend}, &all.linear);
    PutFirst(ref.trust_region, &all.trust_region);
    PutFirst(ref.jacobi_scaling, &all.jacobi);
    PutFirst(ref.threads, &all.threads);
    PutFirst(ref.derivatives, &all.derivatives);
  }

  options.settings.push_back(ref);
  if (combine == "one_at_a_time") {
    auto vary = [&](auto values, auto set) {
      for (size_t k = 1; k < values.size(); ++k) {
        BenchSetting s = ref;
        set(&s, values[k]);
        options.settings.push_back(s);
      }
    };
    vary(all.linear, [](BenchSetting* s, const std::pair<std::string, std::string>& v) {
      s->linear_solver = v.first;
      s->backend = v.second;
    });
    vary(all.trust_region, [](BenchSetting* s, const std::string& v) { s->trust_region = v; });
    vary(all.jacobi, [](BenchSetting* s, bool v) { s->jacobi_scaling = v; });
    vary(all.threads, [](BenchSetting* s, int v) { s->threads = v; });
    vary(all.loss, [](BenchSetting* s, const std::optional<LossOptions>& v) { s->loss = v; });
    vary(all.derivatives, [](BenchSetting* s, const std::string& v) { s->derivatives = v; });
  } else {
    // Dimensions the block does not list stay at the reference's value.
    if (!has_linear) all.linear = {{ref.linear_solver, ref.backend}};
    if (!has_tr) all.trust_region = {ref.trust_region};
    if (!has_jacobi) all.jacobi = {ref.jacobi_scaling};
    if (!has_threads) all.threads = {ref.threads};
    if (!has_loss) all.loss = {std::nullopt};
    if (!has_derivatives) all.derivatives = {ref.derivatives};
    for (const auto& lin : all.linear)
      for (const std::string& tr : all.trust_region)
        for (bool jacobi : all.jacobi)
          for (int threads : all.threads)
            for (const auto& loss : all.loss)
              for (const std::string& der : all.derivatives) {
                BenchSetting s = ref;
                s.linear_solver = lin.first;
                s.backend = lin.second;
                s.trust_region = tr;
                s.jacobi_scaling = jacobi;
                s.threads = threads;
                s.loss = loss;
                s.derivatives = der;
                if (Describe(s, ref) != "reference") options.settings.push_back(s);  // the reference is first already
              }
  }
  for (BenchSetting& s : options.settings) s.name = Describe(s, ref);
  return options;
}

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

  const std::vector<Coordinate> coords = Coordinates(p.layout);
  ParameterValues reference_values;
  const int n = static_cast<int>(options.settings.size());
  for (int k = 0; k < n; ++k) {
    BenchResult r;
    r.setting = options.settings[k];
    const BenchSetting& s = r.setting;
    char head[240];
    std::snprintf(head, sizeof head, "bench [%d/%d] %s", k + 1, n, s.name.c_str());
    r.comparable = true;
    if (s.loss) {
      for (const Dataset& d : p.datasets) r.comparable = r.comparable && SameLoss(d.spec.loss, *s.loss);
    }
    try {
      std::vector<Solved> runs;
      for (int i = 0; i < options.warmup + options.repeats; ++i) {
        ThrowIfInterrupted("the settings bench");
        Solved solved = SolveOnce(p, set, start, s);
        if (i >= options.warmup) runs.push_back(std::move(solved));
      }
      for (const Solved& run : runs) r.times_s.push_back(run.summary.total_time_in_seconds);
      r.median_s = Median(r.times_s);
      r.min_s = *std::min_element(r.times_s.begin(), r.times_s.end());
      r.max_s = *std::max_element(r.times_s.begin(), r.times_s.end());
      // The run whose time is closest to the median, for the split of its time.
      const Solved* median_run = &runs[0];
      for (const Solved& run : runs) {
        if (std::abs(run.summary.total_time_in_seconds - r.median_s) <
            std::abs(median_run->summary.total_time_in_seconds - r.median_s)) {
          median_run = &run;
        }
      }
      const ceres::Solver::Summary& sum = median_run->summary;
      r.preprocessor_s = sum.preprocessor_time_in_seconds;
      r.residual_s = sum.residual_evaluation_time_in_seconds;
      r.jacobian_s = sum.jacobian_evaluation_time_in_seconds;
      r.linear_solver_s = sum.linear_solver_time_in_seconds;
      r.iterations = static_cast<int>(sum.iterations.size()) - 1;
      r.jacobian_evaluations = sum.num_jacobian_evaluations;
      r.initial_cost = sum.initial_cost;
      r.final_cost = sum.final_cost;
      r.termination = ceres::TerminationTypeToString(sum.termination_type);
      r.message = sum.message;
      r.converged = sum.termination_type == ceres::CONVERGENCE;
      if (k == 0) reference_values = median_run->values;
      if (!reference_values.empty()) {
        const std::vector<double> x = CoordinateValues(p.layout, median_run->values, reference_values);
        const std::vector<double> x_ref = CoordinateValues(p.layout, reference_values, reference_values);
        for (size_t c = 0; c < coords.size(); ++c) {
          if (!set.free[coords[c].block][coords[c].index]) continue;
          r.parameter_max_difference = std::max(r.parameter_max_difference, std::abs(x[c] - x_ref[c]));
        }
      }
    } catch (const SettingRefused& e) {
      r.error = e.what();
    }
    if (r.error.empty()) {
      const BenchResult& ref = k == 0 ? r : report.results[0];
      r.cost_relative_difference =
          std::abs(r.final_cost - ref.final_cost) / std::max(ref.final_cost, std::numeric_limits<double>::min());
      r.agrees = r.converged && ref.converged && r.comparable && r.cost_relative_difference <= options.cost_tolerance;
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
                    !r.comparable ? " (another cost function)" : r.agrees ? "" : " (DISAGREES with the reference)");
      reporter.Progress(line);
    } else {
      reporter.Progress(std::string(head) + ": not run: " + r.error);
    }
    report.results.push_back(std::move(r));
  }
  for (int k = 0; k < n; ++k) {
    const BenchResult& r = report.results[k];
    if (r.agrees && (report.fastest_agreeing < 0 || r.median_s < report.results[report.fastest_agreeing].median_s)) {
      report.fastest_agreeing = k;
    }
  }
  return report;
}

nlohmann::json ToJson(const BenchSetting& s) {
  nlohmann::json j = {{"name", s.name},
                      {"linear_solver", s.linear_solver},
                      {"backend", s.backend},
                      {"trust_region", s.trust_region},
                      {"jacobi_scaling", s.jacobi_scaling},
                      {"threads", s.threads},
                      {"derivatives", s.derivatives}};
  j["loss"] = s.loss ? nlohmann::json{{"type", s.loss->type}, {"scale", s.loss->scale}} : nlohmann::json("datasets'");
  return j;
}

nlohmann::json ToJson(const BenchReport& report) {
  nlohmann::json results = nlohmann::json::array();
  for (const BenchResult& r : report.results) {
    nlohmann::json j = {{"setting", ToJson(r.setting)}};
    if (!r.error.empty()) {
      j["error"] = r.error;
    } else {
      j.update({{"times_s", r.times_s},
                {"median_s", r.median_s},
                {"min_s", r.min_s},
                {"max_s", r.max_s},
                {"preprocessor_s", r.preprocessor_s},
                {"residual_evaluation_s", r.residual_s},
                {"jacobian_evaluation_s", r.jacobian_s},
                {"linear_solver_s", r.linear_solver_s},
                {"iterations", r.iterations},
                {"jacobian_evaluations", r.jacobian_evaluations},
                {"initial_cost", r.initial_cost},
                {"final_cost", r.final_cost},
                {"termination", r.termination},
                {"message", r.message},
                {"converged", r.converged},
                {"comparable", r.comparable},
                {"cost_relative_difference", r.cost_relative_difference},
                {"parameter_max_difference", r.parameter_max_difference},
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
