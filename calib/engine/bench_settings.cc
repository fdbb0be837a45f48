#include "calib/engine/bench_settings.h"

#include <mutex>

#include "calib/engine/job_blocks.h"

#include <algorithm>
#include <cstdio>

#include "calib/engine/job.h"
#include "datasets/io/json_reader.h"

namespace calib {
namespace {

// The backends a linear solver runs on (none for the iterative ones).
std::vector<Backend> Backends(LinearSolver solver, const std::vector<Backend>& dense, const std::vector<Backend>& sparse) {
  if (IsDense(solver)) return dense;
  if (IsSparse(solver)) return sparse;
  return {Backend::kNone};
}

std::string LossName(const LossOptions& l) {
  if (l.type == LossType::kNone) return "none";
  char s[80];
  std::snprintf(s, sizeof s, "%s(%g)", LossTypeNames().Name(l.type), l.scale);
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

// Per-sample unknowns (errors in the joint angles): thousands of columns,
// for Schur elimination or sparse factorisation only; their residuals have
// one derivative code (the chain rule).
bool HasNuisance(const CalibrationProblem& p) {
  for (const Dataset& d : p.datasets) {
    if (d.builder->NuisanceSize() > 0) return true;
  }
  return false;
}

// A non-empty array of names from `table` (or from `allowed`, a part of it).
template <class E>
std::vector<E> ChoiceList(JsonObject& obj,
                          const std::string& key,
                          const NameTable<E>& table,
                          const std::vector<E>& allowed = {}) {
  const std::vector<std::string> names = obj.Strings(key);
  if (names.empty()) obj.Fail(key, "expected at least one value");
  std::string list;
  for (const std::string& n : table.Names()) {
    const E v = *table.Find(n);
    if (allowed.empty() || std::find(allowed.begin(), allowed.end(), v) != allowed.end()) {
      list += (list.empty() ? "" : ", ") + n;
    }
  }
  std::vector<E> values;
  for (const std::string& n : names) {
    const std::optional<E> v = table.Find(n);
    if (!v || (!allowed.empty() && std::find(allowed.begin(), allowed.end(), *v) == allowed.end())) {
      obj.Fail(key, "unknown value '" + n + "' (expected one of " + list + ")");
    }
    values.push_back(*v);
  }
  return values;
}

// The non-empty array `key` of `what`; each element must pass `fits`, else
// "expected <element>, got ...".
template <typename T>
std::vector<T> ListOf(JsonObject& obj,
                      const std::string& key,
                      const std::string& what,
                      const std::string& element,
                      bool (*fits)(const nlohmann::json&)) {
  const nlohmann::json& v = obj.Raw(key);
  if (!v.is_array() || v.empty()) obj.Fail(key, "expected a non-empty array of " + what + ", got " + Describe(v));
  std::vector<T> out;
  for (const nlohmann::json& e : v) {
    if (!fits(e)) obj.Fail(key, "expected " + element + ", got " + Describe(e));
    out.push_back(e.get<T>());
  }
  return out;
}

std::vector<bool> BoolList(JsonObject& obj, const std::string& key) {
  return ListOf<bool>(obj, key, "true/false", "true or false", [](const nlohmann::json& e) { return e.is_boolean(); });
}

std::vector<int> ThreadList(JsonObject& obj, const std::string& key) {
  return ListOf<int>(obj, key, "thread counts", "integers in [1, 256]", [](const nlohmann::json& e) {
    return e.is_number_integer() && e.get<long long>() >= 1 && e.get<long long>() <= 256;
  });
}

// Every value of each dimension; the reference's value first.
struct Dimensions {
  std::vector<std::pair<LinearSolver, Backend>> linear;
  std::vector<TrustRegion> trust_region;
  std::vector<bool> jacobi;
  std::vector<int> threads;
  std::vector<std::optional<LossOptions>> loss;
  std::vector<Derivatives> derivatives;
};

const std::vector<Backend> kDenseBackends = {Backend::kEigen, Backend::kLapack};
const std::vector<Backend> kSparseBackends = {Backend::kSuiteSparse, Backend::kEigenSparse};
const std::vector<TrustRegion> kTrustRegions = {
    TrustRegion::kLevenbergMarquardt, TrustRegion::kDoglegTraditional, TrustRegion::kDoglegSubspace};
const std::vector<Derivatives> kDerivatives = {Derivatives::kChainRule, Derivatives::kChainAutodiff, Derivatives::kNumeric};

template <typename T>
void PutFirst(const T& reference, std::vector<T>* values) {
  values->erase(std::remove(values->begin(), values->end(), reference), values->end());
  values->insert(values->begin(), reference);
}

// The values of each dimension, the defaults where the block lists none,
// and which dimensions it lists.
struct BenchDimensions {
  Dimensions all;  // all.linear: from solvers and backends once the block is read
  std::vector<LinearSolver> solvers;
  std::vector<Backend> dense = kDenseBackends, sparse = kSparseBackends;
  bool one_at_a_time = true;
  bool has_linear = false, has_tr = false, has_jacobi = false, has_threads = false, has_loss = false,
       has_derivatives = false;
};

// The one-at-a-time defaults. Per-sample unknowns rule out the dense
// solvers and every derivative code but the chain rule; the Schur solvers
// need blocks to eliminate.
BenchDimensions DefaultDimensions(const CalibrationProblem& p) {
  BenchDimensions d;
  const bool nuisance = HasNuisance(p);
  d.solvers = {LinearSolver::kSparseNormalCholesky, LinearSolver::kCgnr};
  if (!nuisance) d.solvers.insert(d.solvers.begin(), {LinearSolver::kDenseQr, LinearSolver::kDenseNormalCholesky});
  if (HasEliminableBlocks(p) || nuisance) {
    for (LinearSolver s : {LinearSolver::kDenseSchur, LinearSolver::kSparseSchur, LinearSolver::kIterativeSchur}) {
      d.solvers.push_back(s);
    }
  }
  d.all.trust_region = kTrustRegions;
  d.all.jacobi = {true, false};
  d.all.threads = {1, 2};
  d.all.derivatives = nuisance ? std::vector<Derivatives>{Derivatives::kChainRule} : kDerivatives;
  d.all.loss = {std::nullopt};
  LossOptions huber;
  huber.type = LossType::kHuber;
  d.all.loss.push_back(huber);
  return d;
}

// A "bench" block over the defaults: the dimensions it lists into `d`, the
// repeats, warm-up and tolerance into `options`.
void ReadBenchBlock(JsonObject obj, BenchOptions* options, BenchDimensions* d) {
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
  d->one_at_a_time = obj.Choice("combine", "one_at_a_time", {"one_at_a_time", "product"}) == "one_at_a_time";
  options->repeats = obj.Int("repeats", options->repeats, 1, 1000);
  options->warmup = obj.Int("warmup", options->warmup, 0, 100);
  options->cost_tolerance = obj.Positive("cost_tolerance", options->cost_tolerance, 1, "");
  if ((d->has_linear = obj.Has("linear_solver"))) d->solvers = ChoiceList(obj, "linear_solver", LinearSolverNames());
  if (obj.Has("dense_backend")) d->dense = ChoiceList(obj, "dense_backend", BackendNames(), kDenseBackends);
  if (obj.Has("sparse_backend")) d->sparse = ChoiceList(obj, "sparse_backend", BackendNames(), kSparseBackends);
  d->has_linear = d->has_linear || obj.Has("dense_backend") || obj.Has("sparse_backend");
  Dimensions& all = d->all;
  if ((d->has_tr = obj.Has("trust_region"))) all.trust_region = ChoiceList(obj, "trust_region", TrustRegionNames());
  if ((d->has_jacobi = obj.Has("jacobi_scaling"))) all.jacobi = BoolList(obj, "jacobi_scaling");
  if ((d->has_threads = obj.Has("threads"))) all.threads = ThreadList(obj, "threads");
  if ((d->has_derivatives = obj.Has("derivatives"))) {
    all.derivatives = ChoiceList(obj, "derivatives", DerivativesNames());
  }
  if ((d->has_loss = obj.Has("loss"))) {
    all.loss = {std::nullopt};
    for (JsonObject& l : obj.Objects("loss")) all.loss.push_back(ReadLoss(l));
  }
  obj.Finish();
}

// Each dimension varied alone around the reference (whose values go first
// in `all`, so that the others are the variations).
void AddOneAtATime(const BenchSetting& ref, Dimensions* all, std::vector<BenchSetting>* settings) {
  PutFirst({ref.linear_solver, ref.backend}, &all->linear);
  PutFirst(ref.trust_region, &all->trust_region);
  PutFirst(ref.jacobi_scaling, &all->jacobi);
  PutFirst(ref.threads, &all->threads);
  PutFirst(ref.derivatives, &all->derivatives);
  auto vary = [&](auto values, auto set) {
    for (size_t k = 1; k < values.size(); ++k) {
      BenchSetting s = ref;
      set(&s, values[k]);
      settings->push_back(s);
    }
  };
  vary(all->linear, [](BenchSetting* s, const std::pair<LinearSolver, Backend>& v) {
    s->linear_solver = v.first;
    s->backend = v.second;
  });
  vary(all->trust_region, [](BenchSetting* s, TrustRegion v) { s->trust_region = v; });
  vary(all->jacobi, [](BenchSetting* s, bool v) { s->jacobi_scaling = v; });
  vary(all->threads, [](BenchSetting* s, int v) { s->threads = v; });
  vary(all->loss, [](BenchSetting* s, const std::optional<LossOptions>& v) { s->loss = v; });
  vary(all->derivatives, [](BenchSetting* s, Derivatives v) { s->derivatives = v; });
}

// Every combination of the listed values; the dimensions the block does not
// list stay at the reference's value. The reference itself is first already.
void AddProduct(const BenchSetting& ref, const BenchDimensions& d, std::vector<BenchSetting>* settings) {
  Dimensions all = d.all;
  if (!d.has_linear) all.linear = {{ref.linear_solver, ref.backend}};
  if (!d.has_tr) all.trust_region = {ref.trust_region};
  if (!d.has_jacobi) all.jacobi = {ref.jacobi_scaling};
  if (!d.has_threads) all.threads = {ref.threads};
  if (!d.has_loss) all.loss = {std::nullopt};
  if (!d.has_derivatives) all.derivatives = {ref.derivatives};
  for (const auto& lin : all.linear)
    for (TrustRegion tr : all.trust_region)
      for (bool jacobi : all.jacobi)
        for (int threads : all.threads)
          for (const auto& loss : all.loss)
            for (Derivatives der : all.derivatives) {
              BenchSetting s = ref;
              s.linear_solver = lin.first;
              s.backend = lin.second;
              s.trust_region = tr;
              s.jacobi_scaling = jacobi;
              s.threads = threads;
              s.loss = loss;
              s.derivatives = der;
              if (DescribeSetting(s, ref) != "reference") settings->push_back(s);
            }
}

}  // namespace

std::string DescribeSetting(const BenchSetting& s, const BenchSetting& ref) {
  std::string name;
  auto add = [&](const std::string& part) { name += (name.empty() ? "" : ", ") + part; };
  if (s.linear_solver != ref.linear_solver || s.backend != ref.backend) {
    const std::string backend = BackendNames().Name(s.backend);
    add(LinearSolverNames().Name(s.linear_solver) + (backend.empty() ? "" : " (" + backend + ")"));
  }
  if (s.trust_region != ref.trust_region) add(TrustRegionNames().Name(s.trust_region));
  if (s.jacobi_scaling != ref.jacobi_scaling) add(s.jacobi_scaling ? "jacobi scaling" : "no jacobi scaling");
  if (s.threads != ref.threads) add(std::to_string(s.threads) + " threads");
  if (s.loss) add("loss " + LossName(*s.loss));
  if (s.derivatives != ref.derivatives) add(DerivativesNames().Name(s.derivatives) + std::string(" derivatives"));
  return name.empty() ? "reference" : name;
}

BenchSetting ReferenceSetting(const CalibrationProblem& p) {
  BenchSetting s;
  s.name = "reference";
  s.linear_solver = p.solver.linear_solver;
  s.backend = DefaultBackend(s.linear_solver);
  s.trust_region = p.solver.trust_region_strategy;
  s.jacobi_scaling = true;
  s.threads = p.solver.num_threads;
  s.derivatives = Derivatives::kChainRule;
  return s;
}

void RegisterBenchJobBlock() {
  static std::once_flag once;
  std::call_once(once, [] {
    RegisterJobBlock("bench", [](const CalibrationProblem& problem, const nlohmann::json& block) {
      ReadBenchOptions(problem, block, problem.file.string(), "bench");
    });
  });
}

BenchOptions ReadBenchOptions(const CalibrationProblem& p,
                              const nlohmann::json& block,
                              const std::string& file,
                              const std::string& path) {
  const BenchSetting ref = ReferenceSetting(p);
  BenchOptions options;
  BenchDimensions d = DefaultDimensions(p);
  if (!block.is_null()) ReadBenchBlock(JsonObject(block, file, path), &options, &d);
  for (LinearSolver s : d.solvers) {
    for (Backend b : Backends(s, d.dense, d.sparse)) d.all.linear.push_back({s, b});
  }
  options.settings.push_back(ref);
  if (d.one_at_a_time) {
    AddOneAtATime(ref, &d.all, &options.settings);
  } else {
    options.combine_winners = false;  // the product has tried every combination asked for
    AddProduct(ref, d, &options.settings);
  }
  for (BenchSetting& s : options.settings) s.name = DescribeSetting(s, ref);
  return options;
}

nlohmann::json ToJson(const BenchSetting& s) {
  nlohmann::json j = {{"name", s.name},
                      {"linear_solver", LinearSolverNames().Name(s.linear_solver)},
                      {"backend", BackendNames().Name(s.backend)},
                      {"trust_region", TrustRegionNames().Name(s.trust_region)},
                      {"jacobi_scaling", s.jacobi_scaling},
                      {"threads", s.threads},
                      {"derivatives", DerivativesNames().Name(s.derivatives)}};
  j["loss"] = s.loss ? nlohmann::json{{"type", LossTypeNames().Name(s.loss->type)}, {"scale", s.loss->scale}}
                     : nlohmann::json("datasets'");
  return j;
}

}  // namespace calib
