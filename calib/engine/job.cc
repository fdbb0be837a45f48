#include "calib/engine/job.h"

#include <algorithm>

#include "calib/seeds/hand_eye_evaluation.h"
#include "datasets/io/json_reader.h"
#include "datasets/io/robot_io.h"

namespace calib {
namespace {

std::vector<Coordinate> Match(JsonObject& obj, const std::string& key, const RobotModel& model,
                              const std::string& pattern) {
  auto matches = MatchParameters(model, pattern);
  if (matches.empty()) {
    obj.Fail(key, "'" + pattern + "' matches no parameter of robot '" + model.name +
                      "' (names are <joint>.<a|d|alpha|offset> and <frame>.<tx|ty|tz|rx|ry|rz>)");
  }
  return matches;
}

// Bounds and priors act on values, which rotations (a quaternion) do not have.
void NoRotations(JsonObject& obj, const std::string& key, const std::vector<Coordinate>& matches) {
  for (const Coordinate& c : matches) {
    if (c.rotation) obj.Fail(key, c.name + " is a rotation: bounds and priors apply to DH and translation values only");
  }
}

LossOptions ReadLoss(JsonObject obj) {
  LossOptions loss;
  loss.type = obj.Choice("type", "none", {"none", "huber", "cauchy", "soft_l1", "sum_of_norms"});
  loss.scale = obj.Positive("scale", loss.type == "sum_of_norms" ? 1e-3 : 1.0, 1e6, "");
  std::string error;
  if (!loss.IsValid(&error)) obj.Fail("scale", error);
  obj.Finish();
  return loss;
}

SolverOptions ReadSolver(JsonObject obj) {
  SolverOptions s;
  s.linear_solver = obj.Choice("linear_solver", s.linear_solver,
                               {"dense_qr", "dense_normal_cholesky", "sparse_normal_cholesky",
                                "dense_schur", "sparse_schur", "iterative_schur", "cgnr"});
  s.trust_region_strategy = obj.Choice("trust_region_strategy", s.trust_region_strategy,
                                       {"levenberg_marquardt", "dogleg"});
  s.max_iterations = obj.Int("max_iterations", s.max_iterations, 1, 1000000);
  s.function_tolerance = obj.NumberIn("function_tolerance", s.function_tolerance, 0, 1, "");
  s.gradient_tolerance = obj.NumberIn("gradient_tolerance", s.gradient_tolerance, 0, 1, "");
  s.parameter_tolerance = obj.NumberIn("parameter_tolerance", s.parameter_tolerance, 0, 1, "");
  s.num_threads = obj.Int("num_threads", s.num_threads, 1, 256);
  if (obj.Has("loss")) s.loss = ReadLoss(obj.Object("loss"));
  std::string error;
  if (!s.IsValid(&error)) obj.Fail("solver", error);
  obj.Finish();
  return s;
}

void ReadParameters(JsonObject obj, Job* job) {
  const RobotModel& model = job->nominal;
  ParameterSet& set = job->parameters;
  job->free_patterns = obj.Strings("free");
  for (const std::string& p : job->free_patterns) {
    for (const Coordinate& c : Match(obj, "free", model, p)) set.free[c.block][c.index] = true;
  }
  if (obj.Has("fixed")) {
    for (const std::string& p : obj.Strings("fixed")) {
      for (const Coordinate& c : Match(obj, "fixed", model, p)) set.free[c.block][c.index] = false;
    }
  }
  if (obj.Has("bounds")) {
    JsonObject bounds = obj.Object("bounds");
    for (const std::string& p : bounds.Keys()) {
      const std::vector<double> lu = bounds.Numbers(p, 2);
      if (!(lu[0] < lu[1])) bounds.Fail(p, "expected [lower, upper] with lower < upper");
      const std::vector<Coordinate> matches = Match(bounds, p, model, p);
      NoRotations(bounds, p, matches);
      for (const Coordinate& c : matches) {
        const double x = model.BlockData(c.block)[c.index];
        if (x < lu[0] || x > lu[1]) {
          bounds.Fail(p, "nominal value " + std::to_string(x) + " of " + c.name + " is outside the bounds");
        }
        set.lower[c.block][c.index] = lu[0];
        set.upper[c.block][c.index] = lu[1];
      }
    }
    bounds.Finish();
  }
  if (obj.Has("priors")) {
    JsonObject priors = obj.Object("priors");
    for (const std::string& p : priors.Keys()) {
      JsonObject prior = priors.Object(p);
      const double sigma = prior.Positive("sigma", 100, "m or rad");
      const bool has_mean = prior.Has("mean");
      const double mean = has_mean ? prior.NumberIn("mean", -100, 100, "m or rad") : 0.0;
      prior.Finish();
      const std::vector<Coordinate> matches = Match(priors, p, model, p);
      NoRotations(priors, p, matches);
      for (const Coordinate& c : matches) {
        set.prior[c.block][c.index] = {true, has_mean ? mean : model.BlockData(c.block)[c.index], sigma};
      }
    }
    priors.Finish();
  }
  obj.Finish();
  if (set.NumFree() == 0) obj.Fail("free", "no parameter is free: nothing to calibrate");
}

AnalysisOptions ReadAnalysis(JsonObject obj, const RobotModel& model) {
  AnalysisOptions a;
  a.scaling = obj.Choice("scaling", a.scaling, {"column_norm", "prior_sigma"});
  a.rank_tolerance = obj.Number("rank_tolerance", a.rank_tolerance);
  a.weak_threshold = obj.Number("weak_threshold", a.weak_threshold);
  a.coefficient_cutoff = obj.Number("coefficient_cutoff", a.coefficient_cutoff);
  if (obj.Has("prefer")) {
    a.prefer = obj.Strings("prefer");
    for (const std::string& p : a.prefer) Match(obj, "prefer", model, p);
  }
  std::string error;
  if (!a.IsValid(&error)) obj.Fail("rank_tolerance", error);
  obj.Finish();
  return a;
}

}  // namespace

bool SolverOptions::IsValid(std::string* error) const {
  if (!(function_tolerance >= 0) || !(gradient_tolerance >= 0) || !(parameter_tolerance >= 0)) {
    *error = "tolerances must be >= 0";
    return false;
  }
  return loss.IsValid(error);
}

Job LoadJob(const std::filesystem::path& file) {
  const nlohmann::json json = ReadJsonFile(file);
  JsonObject top(json, file.string(), "");
  const std::filesystem::path dir = file.parent_path();
  top.CheckKeys({"name", "description", "robot", "datasets", "parameters", "perturbation", "solver",
                 "analysis", "identifiability", "evaluation"});
  Job job;
  job.file = file;
  job.name = top.String("name", file.stem().string());
  job.description = top.String("description", "");
  job.robot_file = dir / top.String("robot");
  try {
    job.nominal = LoadRobotModel(job.robot_file);
  } catch (const InputError& e) {
    top.Fail("robot", e.what());
  }
  job.parameters = ParameterSet(job.nominal);
  if (top.Has("solver")) job.solver = ReadSolver(top.Object("solver"));
  std::vector<JsonObject> datasets = top.Objects("datasets");
  if (datasets.empty()) top.Fail("datasets", "a job needs at least one dataset");
  for (JsonObject& d : datasets) {
    DatasetSpec spec;
    spec.kind = d.String("kind");
    spec.path = dir / d.String("path");
    spec.name = d.String("name", spec.path.parent_path().filename().string());
    spec.sigma_m = d.Positive("sigma_m", -1, 1, "m");
    spec.loss = d.Has("loss") ? ReadLoss(d.Object("loss")) : job.solver.loss;
    d.Finish();
    for (const DatasetSpec& other : job.datasets) {
      if (other.name == spec.name) d.Fail("name", "two datasets are named '" + spec.name + "'");
    }
    job.datasets.push_back(spec);
  }
  ReadParameters(top.Object("parameters"), &job);
  if (top.Has("perturbation")) {
    JsonObject p = top.Object("perturbation");
    job.perturbation.fraction = p.NumberIn("fraction", 0.0, 0, 1, "");
    if (job.perturbation.fraction >= 1) {
      p.Fail("fraction", "expected a fraction in [0, 1), e.g. 0.1 for 10 %");
    }
    job.perturbation.trials = p.Int("trials", 1, 1, 1000);
    job.perturbation.seed = static_cast<uint64_t>(p.Int("seed", 1, 0, 2147483647));
    p.Finish();
  }
  if (top.Has("analysis")) job.analysis = ReadAnalysis(top.Object("analysis"), job.nominal);
  if (top.Has("evaluation")) {
    job.has_evaluation = true;
    job.evaluation = top.Raw("evaluation");
    ReadHandEyeEvaluation(job.evaluation, file.string(), dir);  // errors now, not after the fit
  }
  if (top.Has("identifiability")) {
    JsonObject ident = top.Object("identifiability");
    job.auto_fix = ident.Bool("auto_fix", false);
    ident.Finish();
  }
  top.Finish();
  return job;
}

}  // namespace calib
