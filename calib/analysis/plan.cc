#include "calib/analysis/plan.h"

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <map>
#include <numeric>

#include "calib/analysis/analysis.h"
#include "calib/analysis/monte_carlo.h"
#include "calib/analysis/pose_selection.h"
#include "calib/engine/job.h"
#include "datasets/io/csv.h"
#include "datasets/io/json_reader.h"
#include "datasets/io/sample_io.h"
#include "models/base/errors.h"
#include "models/base/interrupt.h"
#include "models/kinematic_path.h"

namespace calib {
PlanOptions ReadPlanOptions(JsonObject plan, const std::filesystem::path& file) {
  PlanOptions o;
  plan.Choice("scenario", "tracker", {"tracker"});
  if (plan.Has("candidates_file")) {
    if (plan.Has("candidates")) plan.Fail("candidates", "give candidates or candidates_file, not both");
    o.candidates_file = file.parent_path() / plan.String("candidates_file");
    o.candidates = 100000;  // the file's; pose_counts are checked against it once it is read
  } else {
    o.candidates = plan.Int("candidates", o.candidates, 10, 100000);
  }
  o.test_configurations = plan.Int("test_configurations", o.test_configurations, 1, 100000);
  if (o.candidates_file.empty() && o.candidates + o.test_configurations > 100000) {
    plan.Fail("test_configurations",
              "candidates (" + std::to_string(o.candidates) + ") and test_configurations (" +
                  std::to_string(o.test_configurations) + ") are drawn together: at most 100000 in all");
  }
  if (plan.Has("pose_counts")) {
    const std::vector<double> counts = plan.Numbers("pose_counts", -1);
    if (counts.empty()) plan.Fail("pose_counts", "expected at least one number of poses");
    o.pose_counts.clear();
    for (double c : counts) {
      if (!(c == std::floor(c) && c >= 1 && c < o.candidates)) {
        plan.Fail(
            "pose_counts",
            "expected whole numbers of poses between 1 and candidates - 1 (" + std::to_string(o.candidates - 1) + ")");
      }
      if (!o.pose_counts.empty() && c <= o.pose_counts.back()) plan.Fail("pose_counts", "expected ascending numbers");
      o.pose_counts.push_back(static_cast<int>(c));
    }
  }
  for (int c : o.pose_counts) {
    if (c >= o.candidates) {
      plan.Fail("candidates", "fewer candidates than the largest of pose_counts (" + std::to_string(c) + ")");
    }
  }
  o.criterion = plan.Choice("criterion", o.criterion, PoseCriterionNames());
  if (plan.Has("target_rms_m")) o.target_rms_m = plan.Positive("target_rms_m", 1, "m");
  o.random_subsets = plan.Int("random_subsets", o.random_subsets, 0, 1000);
  o.draws = plan.Int("monte_carlo_draws", o.draws, 0, 100000);
  if (o.draws > 0 && o.draws < 10) plan.Fail("monte_carlo_draws", "expected 0 (no check) or at least 10 draws");
  o.seed = static_cast<uint64_t>(plan.Int("seed", 1, 0, 2147483647));
  ScenarioOptions so;
  so.seed = o.seed;
  so.samples = o.candidates_file.empty() ? o.candidates + o.test_configurations : 1;  // a file: its poses
  so.held_out = 0;
  so.options_file = file.string();
  so.options_path = plan.path().empty() ? "options" : plan.path() + ".options";
  if (plan.Has("options")) so.options = plan.Raw("options");
  if (!so.options.is_object()) plan.Fail("options", "expected an object of tracker-scenario options");
  o.scenario = TrackerScenario::FromOptions(so);
  if (o.scenario.encoder_sigma_rad > 0) {
    plan.Fail("options",
              "encoder_sigma_rad: a plan's covariance holds the measurement noise only; plan without encoder noise");
  }
  plan.Finish();
  return o;
}

namespace {

// The rms and the largest of sqrt(tr(J_i C J_i^T)) over the test
// configurations, C the covariance `cov` of the columns it names.
void Propagate(const IdentificationJacobian& test, const CovarianceReport& cov, double* rms, double* max) {
  std::map<std::string, int> index;
  for (size_t k = 0; k < cov.parameters.size(); ++k) index[cov.parameters[k]] = static_cast<int>(k);
  std::vector<int> column_to_cov;
  for (const FreeColumn& c : test.columns) {
    const auto it = index.find(c.name);
    if (it == index.end()) throw InputError("plan: the covariance lacks " + c.name);
    column_to_cov.push_back(it->second);
  }
  const int m = static_cast<int>(test.J.rows());
  double sum = 0, worst = 0;
  int configurations = 0;
  for (int r0 = 0; r0 < m;) {
    int r1 = r0;
    while (r1 < m && test.sample_of_row[r1] == test.sample_of_row[r0]) ++r1;
    const Eigen::MatrixXd rows = test.J.middleRows(r0, r1 - r0);
    Eigen::MatrixXd R = Eigen::MatrixXd::Zero(rows.rows(), cov.covariance.rows());
    for (int c = 0; c < rows.cols(); ++c) R.col(column_to_cov[c]) = rows.col(c);
    const Eigen::MatrixXd Jm = test.sample_to_metres[test.sample_of_row[r0]] * R;
    const double variance = std::max(0.0, (Jm * cov.covariance * Jm.transpose()).trace());
    sum += variance;
    worst = std::max(worst, variance);
    ++configurations;
    r0 = r1;
  }
  *rms = std::sqrt(sum / std::max(1, configurations));
  *max = std::sqrt(worst);
}

double Median(std::vector<double> v) {
  if (v.empty()) return PlanRow::kNaN;
  std::sort(v.begin(), v.end());
  const size_t h = v.size() / 2;
  return v.size() % 2 ? v[h] : 0.5 * (v[h - 1] + v[h]);
}

std::vector<int> Range(int first, int count) {
  std::vector<int> v(count);
  std::iota(v.begin(), v.end(), first);
  return v;
}

// The mean over the test configurations of H_i^T H_i, H_i the measured
// frame's position Jacobian [m] in the scaled base coordinates of the pose
// blocks (base columns of `id`, pivot order): tr(M^-1 W) is then the mean
// predicted squared error of a choice whose information is M.
Eigen::MatrixXd TestWeight(const IdentificationJacobian& test, const Identifiability& id) {
  const int n = static_cast<int>(id.base.size());
  std::map<std::string, int> column;
  for (size_t c = 0; c < test.columns.size(); ++c) column[test.columns[c].name] = static_cast<int>(c);
  Eigen::MatrixXd W = Eigen::MatrixXd::Zero(n, n);
  int configurations = 0;
  const int m = static_cast<int>(test.J.rows());
  for (int r0 = 0; r0 < m;) {
    int r1 = r0;
    while (r1 < m && test.sample_of_row[r1] == test.sample_of_row[r0]) ++r1;
    const Eigen::MatrixXd Jm = test.sample_to_metres[test.sample_of_row[r0]] * test.J.middleRows(r0, r1 - r0);
    Eigen::MatrixXd H(Jm.rows(), n);
    for (int k = 0; k < n; ++k) {
      const FreeColumn& c = id.columns[id.base[k]];
      const auto it = column.find(c.name);
      if (it == column.end()) throw InputError("plan: the test configurations do not read " + c.name);
      H.col(k) = Jm.col(it->second) * c.scale;
    }
    W.noalias() += H.transpose() * H;
    ++configurations;
    r0 = r1;
  }
  return W / std::max(1, configurations);
}

// tr(M^-1 W) of the chosen blocks; infinite when M is singular.
double MeanSquaredPrediction(const std::vector<Eigen::MatrixXd>& blocks,
                             const std::vector<int>& chosen,
                             const Eigen::MatrixXd& W) {
  Eigen::MatrixXd M = Eigen::MatrixXd::Zero(W.rows(), W.cols());
  for (int k : chosen) M.noalias() += blocks[k].transpose() * blocks[k];
  const Eigen::LDLT<Eigen::MatrixXd> ldlt(M);
  if (ldlt.info() != Eigen::Success || !(ldlt.vectorD().minCoeff() > 1e-14 * ldlt.vectorD().maxCoeff())) {
    return std::numeric_limits<double>::infinity();
  }
  return (ldlt.solve(W)).trace();
}

// Exchange on the predicted accuracy (I-optimal: the mean predicted squared
// error over the test configurations, tr(M^-1 W)): every chosen pose is
// swapped for the candidate that lowers it most, by Woodbury updates, until a
// pass changes nothing. Returns the final tr(M^-1 W).
double AccuracyExchange(const std::vector<Eigen::MatrixXd>& blocks,
                        const Eigen::MatrixXd& W,
                        int max_passes,
                        std::vector<int>* chosen) {
  const int n = static_cast<int>(W.rows());
  const Eigen::MatrixXd I = Eigen::MatrixXd::Identity(n, n);
  std::vector<bool> used(blocks.size(), false);
  for (int k : *chosen) used[k] = true;
  Eigen::MatrixXd M = Eigen::MatrixXd::Zero(n, n);
  for (int k : *chosen) M.noalias() += blocks[k].transpose() * blocks[k];
  Eigen::MatrixXd Minv = M.ldlt().solve(I);
  double f = (Minv * W).trace();
  for (int pass = 0; pass < max_passes; ++pass) {
    bool changed = false;
    for (int& c : *chosen) {
      ThrowIfInterrupted("planning the poses");
      const Eigen::MatrixXd& Gc = blocks[c];
      const Eigen::MatrixXd U = Minv * Gc.transpose();
      const Eigen::MatrixXd A = Eigen::MatrixXd::Identity(Gc.rows(), Gc.rows()) - Gc * U;  // removing c: M - Gc^T Gc
      const Eigen::LDLT<Eigen::MatrixXd> a(A);
      if (a.info() != Eigen::Success || !(a.vectorD().minCoeff() > 1e-9)) continue;  // c is needed for full rank
      const Eigen::MatrixXd P = Minv + U * a.solve(U.transpose());
      const double f_without = (P * W).trace();
      const Eigen::MatrixXd Q = P * W * P;
      int best = -1;
      double best_f = f * (1 - 1e-9);
      for (size_t k = 0; k < blocks.size(); ++k) {
        if (used[k]) continue;
        const Eigen::MatrixXd& Gk = blocks[k];
        const Eigen::MatrixXd B = Eigen::MatrixXd::Identity(Gk.rows(), Gk.rows()) + Gk * P * Gk.transpose();
        const double f_k = f_without - B.ldlt().solve(Gk * Q * Gk.transpose()).trace();
        if (f_k < best_f) {
          best_f = f_k;
          best = static_cast<int>(k);
        }
      }
      if (best < 0) continue;
      used[c] = false;
      used[best] = true;
      M.noalias() -= Gc.transpose() * Gc;
      M.noalias() += blocks[best].transpose() * blocks[best];
      c = best;
      Minv = M.ldlt().solve(I);  // afresh: no drift from the updates
      f = (Minv * W).trace();
      changed = true;
    }
    if (!changed) break;
  }
  std::sort(chosen->begin(), chosen->end());
  return f;
}

// The keys of a job that mean nothing in a plan, refused with the reason.
std::vector<std::pair<std::string, std::string>> RefusedPlanKeys() {
  std::vector<std::pair<std::string, std::string>> refused;
  refused.emplace_back("datasets",
                       "a plan simulates its candidate poses: give a \"plan\" block instead of datasets "
                       "(calib select-poses chooses among the samples of a measured dataset)");
  for (const char* key : {"split", "cross_validation", "perturbation", "evaluation", "bench"}) {
    refused.emplace_back(key,
                         "does not apply to a plan (calib plan reads robot, frames, parameters, "
                         "identifiability, analysis, solver, initial_guess and plan)");
  }
  return refused;
}

// The user's candidates (candidates_file) as the scenario's poses, those the
// cell does not allow to be dropped; the test configurations are drawn.
void UseCandidatesFile(JsonObject& top, const RobotModel& model, PlanOptions* options) {
  TrackerScenario& s = options->scenario;
  try {
    s.poses =
        ReadJointRows(ReadCsv(options->candidates_file), model, FramePath(model, "root", s.frame)->Variables(), {}).q;
  } catch (const InputError& e) {
    top.Fail("plan", std::string("candidates_file: ") + e.what());
  }
  s.drop_unrunnable_poses = true;
  s.held_out = options->test_configurations;
  options->candidates_given = static_cast<int>(s.poses.size());
  options->candidates = options->candidates_given;
}

TrackerSimulation SimulateCandidates(JsonObject& top,
                                     const RobotModel& model,
                                     const PlanOptions& options,
                                     Reporter& rep) {
  const TrackerScenario& s = options.scenario;
  rep.Progress("simulating " + std::to_string(options.candidates) + " candidate and " +
               std::to_string(options.test_configurations) + " test configurations (frame '" + s.frame +
               "' measured in '" + s.reference_frame + "')");
  TrackerSimulation sim;
  try {
    sim = SimulateTracker(model, s, rep);
  } catch (const InputError& e) {
    top.Fail("plan", e.what());
  }
  return sim;
}

// The user's candidates as measured (the pose counts must fit those the
// cell allows), then the drawn test configurations.
void AppendTestConfigurations(JsonObject& top, PlanOptions* options, TrackerSimulation* sim, Reporter& rep) {
  options->candidates_dropped = sim->dropped_poses;
  options->candidates = static_cast<int>(sim->samples.size());
  for (int c : options->pose_counts) {
    if (c >= options->candidates) {
      top.Fail("plan",
               "pose_counts: " + std::to_string(c) + " poses, but only " + std::to_string(options->candidates) +
                   " of the " + std::to_string(options->candidates_given) + " candidates in " +
                   options->candidates_file.string() + " are poses the cell allows");
    }
  }
  // The drawn test configurations follow as samples (their Jacobians) and
  // stay the Monte Carlo check's held-out set.
  sim->samples.insert(sim->samples.end(), sim->held_out.begin(), sim->held_out.end());
  rep.Progress(std::to_string(options->candidates) + " of the " + std::to_string(options->candidates_given) +
               " candidates of " + options->candidates_file.string() + " are poses the cell allows");
}

// The candidates' configurations (the first samples); drawn test
// configurations (the samples after them) also become the held-out set.
std::vector<std::vector<double>> SplitCandidates(const PlanOptions& options, TrackerSimulation* sim) {
  std::vector<std::vector<double>> candidates;
  for (int i = 0; i < static_cast<int>(sim->samples.size()); ++i) {
    if (i < options.candidates) {
      candidates.push_back(sim->samples[i].q);
    } else if (options.candidates_file.empty()) {
      sim->held_out.push_back(sim->samples[i]);
    }
  }
  return candidates;
}

// The problem must be what LoadPlan made of these options.
void CheckPlanProblem(const CalibrationProblem& problem,
                      int C,
                      int T,
                      const std::vector<std::vector<double>>& candidate_configurations) {
  if (problem.datasets.size() != 1 || problem.datasets[0].builder->num_samples() != C + T ||
      static_cast<int>(candidate_configurations.size()) != C) {
    throw InputError(WhereOf(problem) + ": plan: expected one dataset of " + std::to_string(C + T) + " samples");
  }
}

// What a plan says of the problem before any choice.
Plan PlanHeading(const CalibrationProblem& problem, const PlanOptions& o) {
  Plan plan;
  plan.options = o;
  plan.robot = problem.model->name;
  plan.frame = o.scenario.frame;
  plan.reference_frame = o.scenario.reference_frame;
  plan.sigma_m = problem.datasets[0].builder->equivalent_sigma_m();
  plan.mean_range_m = problem.datasets[0].metadata["simulation"].value("mean_range_m", 0.0);
  for (const Variable& v : problem.model->variables) plan.variable_names.push_back(v.name);
  return plan;
}

// What scoring a choice of candidates needs.
struct PlanBasis {
  const CalibrationProblem& problem;  // the candidates, then the test configurations
  const ParameterSet& base_set;       // the free set, the values every candidate leaves dependent held
  int base_parameters;
  const std::vector<std::string>& dependent;
  const std::vector<Eigen::MatrixXd>& blocks;  // each candidate's rows (SampleBlocks)
  const IdentificationJacobian& test_jacobian;
  const Eigen::MatrixXd& W;  // TestWeight
};

// The predicted rms of the chosen candidates `indices` (NaN when they do not
// determine every base parameter).
double Predict(const PlanBasis& b, const std::vector<int>& indices, double* max) {
  *max = PlanRow::kNaN;
  const CalibrationProblem sub = SubsetProblem(b.problem, indices);
  const Identifiability sub_id = AnalyzeIdentifiability(
      ComputeIdentificationJacobian(sub, sub.initial, b.base_set), b.base_set, b.problem.analysis);
  if (sub_id.rank < b.base_parameters) return PlanRow::kNaN;
  const CovarianceReport cov = ComputeCovariance(sub, sub.initial, b.base_set, b.dependent);
  if (!cov.ok) return PlanRow::kNaN;
  double rms = 0;
  Propagate(b.test_jacobian, cov, &rms, max);
  return rms;
}

// "accuracy": the selection exchanged on the predicted accuracy, and the
// same measure over the random choices.
void ExchangeOnAccuracy(const PlanBasis& b, const PoseSelection& sel, PlanRow* row) {
  row->indices = sel.indices;
  row->index = std::sqrt(AccuracyExchange(b.blocks, b.W, 10, &row->indices));
  double sum = 0;
  int finite = 0;
  for (const std::vector<int>& pick : sel.random_choices) {
    const double f = MeanSquaredPrediction(b.blocks, pick, b.W);
    if (std::isfinite(f)) sum += std::sqrt(f), ++finite;
  }
  row->index_random = finite ? sum / finite : PlanRow::kNaN;
}

// The median predicted rms over the random choices that determine every base parameter.
void PredictRandomChoices(const PlanBasis& b, const PoseSelection& sel, PlanRow* row) {
  std::vector<double> random;
  for (const std::vector<int>& pick : sel.random_choices) {
    std::vector<int> sorted = pick;
    std::sort(sorted.begin(), sorted.end());
    double max = 0;
    const double rms = Predict(b, sorted, &max);
    if (std::isfinite(rms)) random.push_back(rms);
  }
  row->random_identifiable = static_cast<int>(random.size());
  row->random_predicted_rms_m = Median(random);
}

// Fresh noise on the chosen poses, a solve per draw (o.draws > 0).
void CheckByMonteCarlo(const CalibrationProblem& problem, const PlanOptions& o, int count, PlanRow* row) {
  if (!row->identifiable) {
    row->monte_carlo_message = "not run: the poses do not determine every identifiable parameter";
    return;
  }
  MonteCarloOptions mo;
  mo.draws = o.draws;
  mo.seed = o.seed * 1000003ULL + static_cast<uint64_t>(count);
  mo.threads = problem.solver.num_threads;
  row->monte_carlo_draws = o.draws;
  try {
    const MonteCarloResult mc = RunMonteCarlo(SubsetProblem(problem, row->indices), mo, SilentReporter());
    row->monte_carlo_rms_m = mc.held_out_rms_m;
    row->monte_carlo_converged = mc.converged;
  } catch (const InputError& e) {
    row->monte_carlo_message = e.what();
  }
}

// The plan's row for `count` poses; the criterion on every candidate into `index_all`.
PlanRow PlanRowFor(const PlanBasis& b, const PlanOptions& o, int count, double* index_all) {
  const bool accuracy = o.criterion == PoseCriterion::kAccuracy;
  PoseSelectionOptions so;
  so.count = count;
  so.criterion = accuracy ? PoseCriterion::kO1 : o.criterion;  // "accuracy" starts from the D-optimal choice
  so.random_subsets = o.random_subsets;
  so.seed = o.seed * 1000003ULL + static_cast<uint64_t>(count);  // each row's random choices its own
  const PoseSelection sel = SelectPoses(b.blocks, so);
  *index_all = sel.index_all;
  PlanRow row;
  row.poses = count;
  row.indices = sel.indices;
  row.index = sel.index_after;
  row.index_random = sel.index_random;
  if (accuracy) ExchangeOnAccuracy(b, sel, &row);
  row.predicted_rms_m = Predict(b, row.indices, &row.predicted_max_m);
  row.identifiable = std::isfinite(row.predicted_rms_m);
  PredictRandomChoices(b, sel, &row);
  if (o.draws > 0) CheckByMonteCarlo(b.problem, o, count, &row);
  return row;
}

std::string RowLine(const PlanOptions& o, const PlanRow& row) {
  char line[300];
  std::snprintf(line,
                sizeof line,
                "%4d poses: %s %.4g (random %.4g); predicted rms %.4g mm (random %.4g mm); Monte Carlo %.4g mm",
                row.poses,
                PoseCriterionNames().Name(o.criterion),
                row.index,
                row.index_random,
                1e3 * row.predicted_rms_m,
                1e3 * row.random_predicted_rms_m,
                1e3 * row.monte_carlo_rms_m);
  return line;
}

}  // namespace

CalibrationProblem LoadPlan(const std::filesystem::path& file,
                            Reporter& reporter,
                            PlanOptions* options,
                            std::vector<std::vector<double>>* candidates) {
  JobDatasets source;
  source.key = "plan";
  source.refused = RefusedPlanKeys();
  source.make = [&](JsonObject& top, const RobotModel& model, Reporter& rep) {
    *options = ReadPlanOptions(top.Object("plan"), file);
    if (!options->candidates_file.empty()) UseCandidatesFile(top, model, options);
    TrackerSimulation sim = SimulateCandidates(top, model, *options, rep);
    // The test configurations are the last samples (their Jacobians come
    // from the same kind of problem) and the held-out set of the Monte Carlo
    // check (true angles: no encoder noise in a plan).
    if (!options->candidates_file.empty()) AppendTestConfigurations(top, options, &sim, rep);
    *candidates = SplitCandidates(*options, &sim);
    return std::vector<Dataset>{TrackerDataset(model, options->scenario, sim, "candidates")};
  };
  return LoadJob(file, reporter, source);
}

Plan MakePlan(const CalibrationProblem& problem,
              const PlanOptions& o,
              const std::vector<std::vector<double>>& candidate_configurations,
              Reporter& reporter) {
  const int C = o.candidates, T = o.test_configurations;
  CheckPlanProblem(problem, C, T, candidate_configurations);
  Plan plan = PlanHeading(problem, o);

  const CalibrationProblem candidates = SubsetProblem(problem, Range(0, C));
  const CalibrationProblem test = SubsetProblem(problem, Range(C, T));
  const ParameterSet& free = problem.parameters;
  const Identifiability id = AnalyzeIdentifiability(
      ComputeIdentificationJacobian(candidates, candidates.initial, free), free, problem.analysis);
  const ParameterSet base_set = FixDependent(free, id);
  plan.free_parameters = static_cast<int>(id.columns.size());
  plan.base_parameters = static_cast<int>(id.base.size());
  for (int d : id.dependent) plan.dependent.push_back(id.columns[d].name);
  reporter.Progress(std::to_string(plan.free_parameters) + " free values, " + std::to_string(plan.base_parameters) +
                    " identifiable from all candidates (" + std::to_string(plan.dependent.size()) +
                    " dependent ones held at nominal)");
  int n = 0;
  const std::vector<Eigen::MatrixXd> blocks = SampleBlocks(candidates, &n);
  plan.candidate_configurations = candidate_configurations;
  plan.test_configurations = test.datasets[0].builder->Configurations();
  const IdentificationJacobian test_jacobian = ComputeIdentificationJacobian(test, test.initial, base_set);
  const Eigen::MatrixXd W = TestWeight(test_jacobian, id);
  const PlanBasis basis{problem, base_set, plan.base_parameters, plan.dependent, blocks, test_jacobian, W};

  double unused = 0;
  plan.predicted_all_rms_m = Predict(basis, Range(0, C), &unused);
  for (int count : o.pose_counts) {
    ThrowIfInterrupted("planning the poses");
    PlanRow row = PlanRowFor(basis, o, count, &plan.index_all);
    reporter.Progress(RowLine(o, row));
    plan.rows.push_back(std::move(row));
  }
  return plan;
}

}  // namespace calib
