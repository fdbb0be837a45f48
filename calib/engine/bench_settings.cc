#include "calib/engine/bench_settings.h"

#include <algorithm>
#include <cstdio>

#include "calib/engine/job.h"
#include "datasets/io/json_reader.h"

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

// Per-sample unknowns (errors in the joint angles): thousands of columns,
// for Schur elimination or sparse factorisation only; their residuals have
// one derivative code (the chain rule).
bool HasNuisance(const CalibrationProblem& p) {
  for (const Dataset& d : p.datasets) {
    if (d.builder->NuisanceSize() > 0) return true;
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

}  // namespace

std::string DescribeSetting(const BenchSetting& s, const BenchSetting& ref) {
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
  const bool nuisance = HasNuisance(p);
  std::vector<std::string> solvers = {"sparse_normal_cholesky", "cgnr"};
  if (!nuisance) solvers.insert(solvers.begin(), {"dense_qr", "dense_normal_cholesky"});
  if (HasEliminableBlocks(p) || nuisance) {
    for (const char* s : {"dense_schur", "sparse_schur", "iterative_schur"}) solvers.push_back(s);
  }
  all.trust_region = kTrustRegions;
  all.jacobi = {true, false};
  all.threads = {1, 2};
  all.derivatives = nuisance ? std::vector<std::string>{"chain_rule"} : kDerivatives;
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
    options.combine_winners = false;  // the product has tried every combination asked for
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
                if (DescribeSetting(s, ref) != "reference")
                  options.settings.push_back(s);  // the reference is first already
              }
  }
  for (BenchSetting& s : options.settings) s.name = DescribeSetting(s, ref);
  return options;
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

}  // namespace calib
