#include "calib/engine/job.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "calib/engine/bench_settings.h"
#include "calib/engine/job_blocks.h"
#include "datasets/io/json_reader.h"
#include "datasets/io/robot_io.h"
#include "models/base/plausible.h"
#include "models/base/quantity.h"

namespace calib {

LossOptions ReadLoss(JsonObject obj) {
  LossOptions loss;
  loss.type = obj.Choice("type", LossType::kNone, LossTypeNames());
  loss.scale = obj.Positive("scale", loss.type == LossType::kSumOfNorms ? 1e-3 : 1.0, 1e6, "");
  std::string error;
  if (!loss.IsValid(&error)) obj.Fail("scale", error);
  obj.Finish();
  return loss;
}

namespace {

std::vector<Coordinate> Match(JsonObject& obj,
                              const std::string& key,
                              const CalibrationProblem& p,
                              const std::string& pattern) {
  auto matches = MatchParameters(p.layout, pattern);
  if (matches.empty()) {
    obj.Fail(key,
             "'" + pattern + "' matches no parameter of robot '" + p.model->name +
                 "' or its datasets (names are <joint>.<a|d|alpha|offset> (DH; beta for Hayati; "
                 "x|y|z|rx|ry|rz|offset for URDF origins), <frame>.<tx|ty|tz|rx|ry|rz> "
                 "and those of the datasets' own blocks)");
  }
  return matches;
}

// Bounds and priors act on values, which rotations (a quaternion) and unit
// vectors do not have.
void NoManifold(JsonObject& obj, const std::string& key, const std::vector<Coordinate>& matches) {
  for (const Coordinate& c : matches) {
    if (c.on_manifold) {
      obj.Fail(key,
               c.name +
                   " is a rotation or a direction: bounds and priors apply to DH, translation and other "
                   "plain values only");
    }
  }
}

SolverOptions ReadSolver(JsonObject obj) {
  SolverOptions s;
  s.linear_solver = obj.Choice("linear_solver", s.linear_solver, LinearSolverNames());
  s.trust_region_strategy = obj.Choice("trust_region_strategy", s.trust_region_strategy, TrustRegionNames());
  if (s.trust_region_strategy != TrustRegion::kLevenbergMarquardt && !Factorizes(s.linear_solver)) {
    obj.Fail("trust_region_strategy",
             std::string("dogleg needs a factorizing linear solver; with linear_solver ") +
                 LinearSolverNames().Name(s.linear_solver) +
                 " use levenberg_marquardt (Ceres supports iterative solvers only there)");
  }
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

// "bounds": {pattern: [lower, upper]} on plain values, the nominal inside.
void ReadBounds(JsonObject bounds, const CalibrationProblem& pr, ParameterSet* set) {
  for (const std::string& p : bounds.Keys()) {
    const std::vector<double> lu = bounds.Numbers(p, 2);
    if (!(lu[0] < lu[1])) bounds.Fail(p, "expected [lower, upper] with lower < upper");
    const std::vector<Coordinate> matches = Match(bounds, p, pr, p);
    NoManifold(bounds, p, matches);
    for (const Coordinate& c : matches) {
      const double x = pr.initial[c.block][c.index];
      if (x < lu[0] || x > lu[1]) {
        bounds.Fail(p, "nominal value " + std::to_string(x) + " of " + c.name + " is outside the bounds");
      }
      set->lower[c.block][c.index] = lu[0];
      set->upper[c.block][c.index] = lu[1];
    }
  }
  bounds.Finish();
}

// The manufacturer's tolerances: a prior at the nominal value on every
// value of the robot (its joints and its own frames' translations; not
// the set-up's), lengths with sigma length_m, angles with angle_rad.
// Patterns override them.
void ReadTolerancePriors(JsonObject& priors, const CalibrationProblem& pr, ParameterSet* set) {
  for (const char* key : {"length_m", "angle_rad"}) {
    if (!priors.Has(key)) continue;
    const bool lengths = std::string(key) == "length_m";
    // A tolerance is a bound (the value anywhere within +-t of nominal): the
    // prior is the uniform distribution's sigma, t / sqrt(3).
    const double sigma = priors.Sigma(key, lengths ? 1.0 : 0.5, lengths ? "m" : "rad") / std::sqrt(3.0);
    if (sigma < plausible::kMinSigma) {
      priors.Fail(key, "a tolerance t gives sigma t/sqrt(3): " + plausible::SigmaRule());
    }
    for (const Coordinate& c : Coordinates(pr.layout)) {
      if (c.block >= pr.layout.num_model_blocks() || pr.setup[c.block] || c.on_manifold || c.length != lengths) {
        continue;
      }
      set->prior[c.block][c.index] = {true, pr.initial[c.block][c.index], sigma};
    }
  }
}

// "priors": the tolerances, then {pattern: {sigma, mean (the nominal when absent)}}.
void ReadPriors(JsonObject priors, const CalibrationProblem& pr, ParameterSet* set) {
  ReadTolerancePriors(priors, pr, set);
  for (const std::string& p : priors.Keys()) {
    if (p == "length_m" || p == "angle_rad") continue;
    JsonObject prior = priors.Object(p);
    const double sigma = prior.Sigma("sigma", 100, "m or rad");
    const bool has_mean = prior.Has("mean");
    const double mean = has_mean ? prior.NumberIn("mean", -100, 100, "m or rad") : 0.0;
    prior.Finish();
    const std::vector<Coordinate> matches = Match(priors, p, pr, p);
    NoManifold(priors, p, matches);
    for (const Coordinate& c : matches) {
      set->prior[c.block][c.index] = {true, has_mean ? mean : pr.initial[c.block][c.index], sigma};
    }
  }
  priors.Finish();
}

void ReadParameters(JsonObject obj, CalibrationProblem* problem) {
  const CalibrationProblem& pr = *problem;
  ParameterSet& set = problem->parameters;
  problem->free_patterns = obj.Strings("free");
  for (const std::string& p : problem->free_patterns) {
    for (const Coordinate& c : Match(obj, "free", pr, p)) set.free[c.block][c.index] = true;
  }
  if (obj.Has("fixed")) {
    for (const std::string& p : obj.Strings("fixed")) {
      for (const Coordinate& c : Match(obj, "fixed", pr, p)) set.free[c.block][c.index] = false;
    }
  }
  if (obj.Has("bounds")) ReadBounds(obj.Object("bounds"), pr, &set);
  if (obj.Has("priors")) ReadPriors(obj.Object("priors"), pr, &set);
  obj.Finish();
  if (set.NumFree() == 0)
    obj.Fail("free",
             "no parameter is free: nothing to calibrate (to score a model on these data: calib "
             "evaluate MODEL.json DATASET.json --out DIR)");
}

AnalysisOptions ReadAnalysis(JsonObject obj, const CalibrationProblem& problem) {
  AnalysisOptions a;
  a.scaling = obj.Choice("scaling", a.scaling, ColumnScalingNames());
  // Each is checked on its own so that the message names the key at fault.
  const auto fraction = [&obj](const char* key, double fallback, bool zero_allowed) {
    const double x = obj.Number(key, fallback);
    if (!((zero_allowed ? x >= 0 : x > 0) && x < 1)) {
      obj.Fail(key,
               std::string("expected a number in ") + (zero_allowed ? "[0" : "(0") + ", 1), got " +
                   Describe(obj.value().at(key)));
    }
    return x;
  };
  a.rank_tolerance = fraction("rank_tolerance", a.rank_tolerance, false);
  a.weak_threshold = fraction("weak_threshold", a.weak_threshold, false);
  a.coefficient_cutoff = fraction("coefficient_cutoff", a.coefficient_cutoff, true);
  if (!(a.weak_threshold > a.rank_tolerance)) {
    obj.Fail(obj.Has("weak_threshold") ? "weak_threshold" : "rank_tolerance",
             "weak_threshold (" + JsonText(a.weak_threshold) + ") must lie above rank_tolerance (" +
                 JsonText(a.rank_tolerance) +
                 "): a direction is weak between the two, unidentifiable below rank_tolerance");
  }
  a.bias_correction_draws = obj.Int("bias_correction_draws", 0, 0, 100000);
  if (a.bias_correction_draws > 0 && a.bias_correction_draws < 10) {
    obj.Fail("bias_correction_draws", "expected 0 (no correction) or at least 10 draws, got " +
                                          std::to_string(a.bias_correction_draws));
  }
  if (obj.Has("prefer")) {
    a.prefer = obj.Strings("prefer");
    for (const std::string& p : a.prefer) Match(obj, "prefer", problem, p);
  }
  obj.Finish();
  return a;
}

// The robot, with the job's own frames (the measurement setup: a tracker, a
// reflector, a fixture that the robot file does not have) added.
std::shared_ptr<const RobotModel> ReadRobot(JsonObject& top, const std::filesystem::path& robot_file, int* own_frames) {
  RobotModel model;
  try {
    model = LoadRobotModel(robot_file);
  } catch (const InputError& e) {
    top.Fail("robot", e.what());
  }
  *own_frames = static_cast<int>(model.frames.size());
  if (top.Has("frames")) {
    AddFrames(top, "frames", &model);
    std::string error;
    if (!model.Finalize(&error)) top.Fail("frames", error);
  }
  return std::make_shared<const RobotModel>(std::move(model));
}

// Every entry is read and checked before any dataset is loaded, so that a
// mistake in the last one shows before the expensive work.
std::vector<DatasetSpec> ReadDatasetSpecs(JsonObject& top,
                                          const std::filesystem::path& dir,
                                          const SolverOptions& solver) {
  std::vector<JsonObject> entries = top.Objects("datasets");
  if (entries.empty()) top.Fail("datasets", "a job needs at least one dataset");
  std::vector<DatasetSpec> specs;
  for (JsonObject& d : entries) {
    DatasetSpec spec;
    spec.kind = d.String("kind");
    CheckKnownKind(spec.kind, d.Where("kind"));
    spec.path = dir / d.String("path");
    spec.name = d.String("name", spec.path.parent_path().filename().string());
    if (d.Has("sigma_m")) spec.sigma_m = d.Sigma("sigma_m", 1, "m");
    spec.loss = d.Has("loss") ? ReadLoss(d.Object("loss")) : solver.loss;
    spec.joint_corrections = d.Bool("joint_corrections", false);
    if (spec.joint_corrections &&
        (solver.linear_solver == LinearSolver::kDenseQr || solver.linear_solver == LinearSolver::kDenseNormalCholesky)) {
      d.Fail("joint_corrections",
             std::string("every sample gets unknowns of its own: solve with a Schur solver (solver.linear_solver "
                         "sparse_schur, dense_schur or iterative_schur) or sparse_normal_cholesky, not ") +
                 LinearSolverNames().Name(solver.linear_solver));
    }
    if (d.Has("encoder_sigma_rad")) spec.encoder_sigma_rad = d.Sigma("encoder_sigma_rad", 0.1, "rad");
    d.Finish();
    spec.entry = d.Location();
    for (const DatasetSpec& other : specs) {
      if (other.name == spec.name) d.Fail("name", "two datasets are named '" + spec.name + "'");
    }
    specs.push_back(spec);
  }
  return specs;
}

std::vector<Dataset> LoadDatasets(const std::vector<DatasetSpec>& specs, const RobotModel& model, Reporter& reporter) {
  std::vector<Dataset> datasets;
  for (const DatasetSpec& spec : specs) {
    reporter.Progress("loading dataset '" + spec.name + "' (" + spec.path.string() + ")");
    datasets.push_back(LoadDataset(spec, model, reporter));
    char line[160];
    std::snprintf(line,
                  sizeof line,
                  "  %d samples, sigma %s",
                  datasets.back().builder->num_samples(),
                  Length(datasets.back().builder->equivalent_sigma_m()).c_str());
    reporter.Progress(line);
  }
  return datasets;
}

// `split` {fraction, seed} or `cross_validation` {folds, seed}: one of them.
ValidationOptions ReadValidation(JsonObject& top) {
  ValidationOptions o;
  if (top.Has("split") && top.Has("cross_validation")) {
    top.Fail("cross_validation", "a job validates by a split or by cross-validation, not both");
  }
  if (top.Has("split")) {
    JsonObject s = top.Object("split");
    o.method = ValidationMethod::kSplit;
    o.fraction = s.NumberIn("fraction", 0.2, 0, 1, "");
    if (!(o.fraction > 0 && o.fraction < 1)) s.Fail("fraction", "expected a share in (0, 1), e.g. 0.2 for 20 %");
    o.seed = static_cast<uint64_t>(s.Int("seed", 1, 0, 2147483647));
    s.Finish();
  } else if (top.Has("cross_validation")) {
    JsonObject c = top.Object("cross_validation");
    o.method = ValidationMethod::kCrossValidation;
    o.folds = c.Int("folds", 5, 2, 100);
    o.seed = static_cast<uint64_t>(c.Int("seed", 1, 0, 2147483647));
    c.Finish();
  }
  return o;
}

// "workspace": where the robot will be commanded (WorkspaceOptions).
WorkspaceOptions ReadWorkspace(JsonObject w, const std::filesystem::path& dir, const RobotModel& model) {
  WorkspaceOptions o;
  if (w.Has("file")) {
    o.file = dir / w.String("file");
    for (const char* key : {"configurations", "seed", "margin_rad", "frame", "min", "max"}) {
      if (w.Has(key)) w.Fail(key, "a workspace is read from a file or drawn, not both");
    }
    w.Finish();
    return o;
  }
  o.configurations = w.Int("configurations", o.configurations, 1, 100000);
  o.seed = static_cast<uint64_t>(w.Int("seed", 1, 0, 2147483647));
  o.margin_rad = w.NumberIn("margin_rad", 0.0, 0, 1, "rad");
  if (w.Has("frame") || w.Has("min") || w.Has("max")) {
    o.frame = w.String("frame");
    if (model.FrameIndex(o.frame) < 0) {
      w.Fail("frame", "robot '" + model.name + "' has no frame '" + o.frame + "' (a job's own frames count)");
    }
    o.box_min = w.Numbers("min", 3);
    o.box_max = w.Numbers("max", 3);
    for (int i = 0; i < 3; ++i) {
      if (!(std::abs(o.box_min[i]) <= 100 && std::abs(o.box_max[i]) <= 100)) {
        w.Fail("min", "expected three numbers within 100 m of the root");
      }
      if (!(o.box_min[i] < o.box_max[i])) w.Fail("max", "expected above min on every axis");
    }
  }
  w.Finish();
  return o;
}

void ReadPerturbation(JsonObject p, Perturbation* perturbation) {
  perturbation->fraction = p.NumberIn("fraction", 0.0, 0, 1, "");
  if (perturbation->fraction > 1) p.Fail("fraction", "expected a fraction in [0, 1], e.g. 0.1 for 10 %");
  perturbation->trials = p.Int("trials", 1, 1, 1000);
  perturbation->seed = static_cast<uint64_t>(p.Int("seed", 1, 0, 2147483647));
  p.Finish();
}

// The keys a job may have: its own, the datasets' (`source_key`), and the
// blocks commands and protocols register.
std::vector<std::string> JobKeys(const std::string& source_key) {
  std::vector<std::string> keys = {"name",
                                   "description",
                                   "robot",
                                   "frames",
                                   "initial_guess",
                                   source_key,
                                   "parameters",
                                   "perturbation",
                                   "solver",
                                   "analysis",
                                   "identifiability",
                                   "split",
                                   "cross_validation",
                                   "workspace",
                                   "accept_implausible"};
  for (const std::string& key : RegisteredJobBlocks()) keys.push_back(key);
  return keys;
}

// Another file for each dataset named in `replaced`.
void ReplaceDatasetPaths(JsonObject& top,
                         const std::map<std::string, std::filesystem::path>& replaced,
                         std::vector<DatasetSpec>* specs) {
  for (const auto& [name, path] : replaced) {
    auto it = std::find_if(specs->begin(), specs->end(), [&](const DatasetSpec& s) { return s.name == name; });
    if (it == specs->end()) top.Fail("datasets", "no dataset named '" + name + "' to replace");
    it->path = path;
  }
}

// A command's or protocol's own blocks, checked by whoever registered them.
void CheckRegisteredBlocks(JsonObject& top, const CalibrationProblem& problem) {
  nlohmann::json blocks = nlohmann::json::object();
  for (const std::string& key : RegisteredJobBlocks()) {
    if (top.Has(key)) blocks[key] = top.Raw(key);
  }
  CheckJobBlocks(problem, blocks);
}

}  // namespace

void GuessInitialValues(CalibrationProblem* p, Reporter& reporter) {
  const int blocks = p->model->NumBlocks();
  // A block is guessed only when all of it is free: a value the job holds
  // stays where the job put it.
  std::vector<bool> free(blocks, false);
  for (int b = 0; b < blocks; ++b) {
    const std::vector<bool>& f = p->parameters.free[b];
    free[b] = !f.empty() && std::all_of(f.begin(), f.end(), [](bool x) { return x; });
  }
  for (size_t d = 0; d < p->datasets.size(); ++d) {
    const std::string line =
        p->datasets[d].builder->GuessInitialValues(DatasetView(*p, static_cast<int>(d), &p->initial), free);
    if (line.empty()) continue;
    p->initial_guesses.push_back(p->datasets[d].spec.name + ": " + line);
    reporter.Progress(p->initial_guesses.back());
  }
}


CalibrationProblem LoadJob(const std::filesystem::path& file, Reporter& reporter, const JobDatasets& source) {
  RegisterBenchJobBlock();  // the engine's own (calib bench reads it); a protocol registers its block itself
  const nlohmann::json json = ReadJsonFile(file);
  JsonObject top(json, file.string(), "");
  for (const auto& [key, why] : source.refused) {
    if (top.Has(key)) top.Fail(key, why);
  }
  const std::filesystem::path dir = file.parent_path();
  top.CheckKeys(JobKeys(source.key));
  const std::filesystem::path robot_file = dir / top.String("robot");
  int robot_frames = 0;  // the robot file's own; the job's come after them
  const std::shared_ptr<const RobotModel> model = ReadRobot(top, robot_file, &robot_frames);
  SolverOptions solver;
  if (top.Has("solver")) solver = ReadSolver(top.Object("solver"));
  std::vector<DatasetSpec> specs;
  if (!source.make) specs = ReadDatasetSpecs(top, dir, solver);
  ReplaceDatasetPaths(top, source.replaced, &specs);
  const ValidationOptions validation = ReadValidation(top);
  CalibrationProblem problem =
      MakeProblem(model, source.make ? source.make(top, *model, reporter) : LoadDatasets(specs, *model, reporter));
  problem.validation = validation;
  problem.accept_implausible = top.Bool("accept_implausible", false);
  if (top.Has("workspace")) problem.workspace = ReadWorkspace(top.Object("workspace"), dir, *model);
  for (int f = robot_frames; f < static_cast<int>(model->frames.size()); ++f) {
    MarkSetupFrame(&problem, f);
  }
  problem.file = file;
  problem.robot_file = robot_file;
  problem.name = top.String("name", file.stem().string());
  problem.description = top.String("description", "");
  problem.solver = solver;
  ReadParameters(top.Object("parameters"), &problem);
  if (top.Bool("initial_guess", true)) GuessInitialValues(&problem, reporter);
  if (top.Has("perturbation")) ReadPerturbation(top.Object("perturbation"), &problem.perturbation);
  problem.workspace_configurations = WorkspaceConfigurations(problem, &problem.workspace_source);
  if (top.Has("analysis")) problem.analysis = ReadAnalysis(top.Object("analysis"), problem);
  if (top.Has("identifiability")) {
    JsonObject ident = top.Object("identifiability");
    problem.auto_fix = ident.Bool("auto_fix", false);
    ident.Finish();
  }
  CheckRegisteredBlocks(top, problem);
  top.Finish();
  return problem;
}

}  // namespace calib
