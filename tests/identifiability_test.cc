// Identifiability analysis on cases whose null space is known by hand, and on
// the seed's 48-parameter iCub problem (checked by finite differences).
#include <gtest/gtest.h>

#include <random>

#include "calib/analysis/analysis.h"
#include "calib/engine/assembly.h"
#include "calib/engine/job.h"
#include "calib/seeds/hand_eye_evaluation.h"
#include "datasets/io/robot_io.h"
#include "models/base/errors.h"
#include "models/kinematic_path.h"
#include "problems/position/position_builder.h"
#include "tests/test_util.h"

namespace calib {
namespace {

using test::Source;

struct LinkSpec {
  double a, d, alpha, offset;
};

// Two links with parallel z axes (alpha = 0), and their values but the
// twists: the arm of most cases below.
const std::vector<LinkSpec> kParallelLinks = {{0.3, 0.1, 0, 0}, {0.2, 0.05, 0, 0}};
const std::vector<std::string> kTwoLinksButTwists = {"j1.a", "j1.d", "j1.offset", "j2.a", "j2.d", "j2.offset"};

// A serial arm of revolute DH links and a "tip" frame at `tip` in the last
// link's frame.
RobotModel ArmModel(const std::vector<LinkSpec>& links, const Eigen::Vector3d& tip) {
  nlohmann::json robot = {{"name", "arm"}, {"joints", nlohmann::json::array()}};
  nlohmann::json names = nlohmann::json::array();
  for (size_t i = 0; i < links.size(); ++i) {
    const std::string j = "j" + std::to_string(i + 1);
    robot["joints"].push_back({{"name", j},
                               {"a", links[i].a},
                               {"d", links[i].d},
                               {"alpha", links[i].alpha},
                               {"offset", links[i].offset},
                               {"limits", {-3.0, 3.0}}});
    names.push_back(j);
  }
  robot["chains"] = {{{"name", "arm"}, {"joints", names}}};
  robot["frames"] = {{{"name", "tip"},
                      {"parent", names.back()},
                      {"transform", {{"xyz", {tip.x(), tip.y(), tip.z()}}, {"rpy", {0, 0, 0}}}}},
                     // a frame on no measured path
                     {{"name", "aside"}, {"parent", "root"}, {"transform", {{"xyz", {1, 0, 0}}, {"rpy", {0, 0, 0}}}}}};
  return RobotModelFromJson(robot, "arm");
}

struct ArmOptions {
  int samples = 40;
  double noise_m = 0;           // Gaussian noise per axis of the simulated positions
  bool noise_stated = true;     // else the residuals are in metres
  std::vector<LinkSpec> truth;  // the true arm (default: the nominal one)
};

ArmOptions Sampled(int samples, double noise_m) {
  ArmOptions o;
  o.samples = samples;
  o.noise_m = noise_m;
  return o;
}

// The arm's tip positions in the root at random angles as an in-memory
// position dataset, measured on the true arm; `free` patterns freed.
CalibrationProblem ArmProblem(const std::vector<LinkSpec>& links,
                              const Eigen::Vector3d& tip,
                              const std::vector<std::string>& free,
                              const ArmOptions& o = {}) {
  const RobotModel model = ArmModel(links, tip);
  const RobotModel truth = o.truth.empty() ? model : ArmModel(o.truth, tip);
  const std::shared_ptr<const KinematicPath> path = FramePath(model, "root", "tip");
  std::mt19937_64 rng(42);
  std::uniform_real_distribution<double> angle(-2.5, 2.5);
  std::normal_distribution<double> noise(0.0, o.noise_m);
  const NoiseModel stated = NoiseModel::Isotropic(o.noise_m > 0 ? o.noise_m : 1e-3);
  std::vector<PointSample> samples;
  for (int s = 0; s < o.samples; ++s) {
    PointSample p;
    for (size_t v = 0; v < model.variables.size(); ++v) p.q.push_back(angle(rng));
    p.target = path->Evaluate(truth, p.q.data()).topRightCorner<3, 1>();
    for (int i = 0; i < 3; ++i) p.target[i] += o.noise_m > 0 ? noise(rng) : 0.0;
    p.noise = o.noise_stated ? stated : NoiseModel::Unstated();
    samples.push_back(p);
  }
  Dataset d = InMemoryDataset("arm", MakePositionBuilder(model, "tip", "root", std::move(samples)));
  if (!o.truth.empty()) d.truth = std::make_shared<RobotModel>(truth);
  CalibrationProblem problem = MakeProblem(std::make_shared<RobotModel>(model), {d});
  for (const std::string& pattern : free) {
    for (const Coordinate& c : MatchParameters(problem.layout, pattern))
      problem.parameters.free[c.block][c.index] = true;
  }
  return problem;
}

Analysis AnalyzeProblem(const CalibrationProblem& problem) {
  return AnalyzeAt(problem, problem.initial, problem.parameters);
}

double Coefficient(const Combination& c, const std::string& name) {
  for (const Term& t : c.terms) {
    if (t.name == name) return t.coefficient;
  }
  return 0.0;
}

TEST(Identifiability, PlanarArmSeesOnlyTheSumOfParallelOffsets) {
  // Two parallel z axes (alpha = 0): d1 and d2 both shift the tip along z.
  const Analysis a =
      AnalyzeProblem(ArmProblem(kParallelLinks, Eigen::Vector3d::Zero(), kTwoLinksButTwists, Sampled(40, 0)));
  const Identifiability& id = a.identifiability;
  EXPECT_EQ(id.columns.size(), 6u);
  EXPECT_EQ(id.rank, 5);
  ASSERT_EQ(id.unidentifiable.size(), 1u);
  const Combination& c = id.unidentifiable[0];
  ASSERT_EQ(c.terms.size(), 2u);
  EXPECT_NEAR(std::abs(Coefficient(c, "j1.d")), 1.0, 1e-9);
  EXPECT_NEAR(Coefficient(c, "j1.d") + Coefficient(c, "j2.d"), 0.0, 1e-9);  // d1 - d2 is unseen
  EXPECT_NE(c.words.find("only their sum"), std::string::npos) << c.words;
  EXPECT_LT(c.singular_value, 1e-10);
  ASSERT_EQ(id.dependents.size(), 1u);
  EXPECT_EQ(id.base.size(), 5u);
  // The dependent d is expressed as exactly the other d.
  const DependentParameter& dep = id.dependents[0];
  ASSERT_EQ(dep.expression.size(), 1u);
  EXPECT_NEAR(dep.expression[0].coefficient, 1.0, 1e-9);
  EXPECT_LT(dep.fit_residual, 1e-10);
}

TEST(Identifiability, FewerResidualsThanParametersBoundTheRank) {
  // Two tip positions (6 residuals) for a 3-link arm's 9 values: the SVD has
  // only 6 values; the 3 missing ones are zero, never read past the end.
  const Analysis a =
      AnalyzeProblem(ArmProblem({{0.3, 0.1, 0.5, 0}, {0.2, 0.05, -0.4, 0}, {0.1, 0.02, 0.3, 0}},
                                Eigen::Vector3d(0.05, 0.02, 0.01),
                                {"j1.a", "j1.d", "j1.offset", "j2.a", "j2.d", "j2.offset", "j3.a", "j3.d", "j3.offset"},
                                Sampled(2, 0)));
  const Identifiability& id = a.identifiability;
  EXPECT_EQ(id.num_residuals, 6);
  ASSERT_EQ(id.singular_values.size(), 9);
  EXPECT_LE(id.rank, 6);
  EXPECT_GE(id.rank, 5);
  for (int i = 6; i < 9; ++i) EXPECT_EQ(id.singular_values[i], 0.0);
  EXPECT_EQ(id.unidentifiable.size(), static_cast<size_t>(9 - id.rank));
  EXPECT_EQ(id.base.size(), static_cast<size_t>(id.rank));
}

TEST(Identifiability, NearlyParallelAxesMakeTheOffsetsWeaklyIdentifiable) {
  // Tilting the first axis by 3 mrad separates d1 from d2, but barely: the
  // direction d1 - d2 is above the rank tolerance and listed as weak.
  const Analysis a = AnalyzeProblem(ArmProblem(
      {{0.3, 0.1, 0.003, 0}, {0.2, 0.05, 0, 0}}, Eigen::Vector3d::Zero(), kTwoLinksButTwists, Sampled(40, 0)));
  const Identifiability& id = a.identifiability;
  EXPECT_EQ(id.rank, 6);
  EXPECT_TRUE(id.unidentifiable.empty());
  ASSERT_EQ(id.weakly_identifiable.size(), 1u);
  const Combination& c = id.weakly_identifiable[0];
  EXPECT_NEAR(std::abs(Coefficient(c, "j1.d")), 1.0, 1e-3);
  EXPECT_NEAR(Coefficient(c, "j1.d") + Coefficient(c, "j2.d"), 0.0, 1e-3);
  EXPECT_LT(c.singular_value / id.singular_values[0], 1e-2);
}

TEST(Identifiability, PreferredParametersEnterTheBaseSetFirst) {
  for (const char* preferred : {"j1.d", "j2.d"}) {
    CalibrationProblem problem = ArmProblem(kParallelLinks, Eigen::Vector3d::Zero(), kTwoLinksButTwists);
    problem.analysis.prefer = {preferred};
    const Analysis a = AnalyzeProblem(problem);
    ASSERT_EQ(a.identifiability.dependents.size(), 1u);
    const std::string other = std::string(preferred) == "j1.d" ? "j2.d" : "j1.d";
    EXPECT_EQ(a.identifiability.dependents[0].name, other);
    EXPECT_EQ(a.identifiability.columns[a.identifiability.base[0]].name, preferred);
  }
}

TEST(Identifiability, ConsecutiveParallelAxesLoseAllButOneOffset) {
  const Analysis a =
      AnalyzeProblem(ArmProblem({{0.3, 0.1, 0, 0}, {0.25, 0.05, 0, 0.3}, {0.15, -0.02, 0, -0.2}},
                                Eigen::Vector3d::Zero(),
                                {"j1.a", "j1.d", "j1.offset", "j2.a", "j2.d", "j2.offset", "j3.a", "j3.d", "j3.offset"},
                                Sampled(60, 0)));
  const Identifiability& id = a.identifiability;
  EXPECT_EQ(id.rank, 7);
  ASSERT_EQ(id.unidentifiable.size(), 2u);
  int d_in_base = 0;
  for (int b : id.base) d_in_base += id.columns[b].coord == kDhD;
  EXPECT_EQ(d_in_base, 1);
  for (const DependentParameter& d : id.dependents) {
    EXPECT_EQ(d.name.substr(2), ".d");
    ASSERT_EQ(d.expression.size(), 1u);
    EXPECT_NEAR(d.expression[0].coefficient, 1.0, 1e-9);  // each acts exactly like the base d
  }
  for (const Combination& c : id.unidentifiable) {
    for (const Term& t : c.terms) EXPECT_EQ(t.name.substr(2), ".d") << c.words;
  }
}

TEST(Identifiability, TipOnTheLastXAxisDoesNotSeeTheLastTwist) {
  // The tip lies on x of the last frame: rotating that frame about its x axis
  // (alpha of the last link) moves nothing.
  const Analysis a = AnalyzeProblem(ArmProblem(kParallelLinks,
                                               Eigen::Vector3d(0.1, 0, 0),
                                               {"j1.a", "j1.offset", "j2.a", "j2.d", "j2.alpha", "j2.offset"},
                                               Sampled(40, 0)));
  const Identifiability& id = a.identifiability;
  EXPECT_EQ(id.rank, 5);
  ASSERT_EQ(id.unidentifiable.size(), 1u);
  ASSERT_EQ(id.unidentifiable[0].terms.size(), 1u);
  EXPECT_EQ(id.unidentifiable[0].terms[0].name, "j2.alpha");
  EXPECT_NE(id.unidentifiable[0].words.find("not seen at all"), std::string::npos);
}

TEST(Identifiability, GenericTipPointHasOneRedundantLastLinkValue) {
  // A point fixed to the last link traces a circle about the last joint axis:
  // radius, height and phase are seen, so its 4 DH values hold one unseen
  // combination, and nothing else is lost.
  const Analysis a =
      AnalyzeProblem(ArmProblem({{0.05, 0.3, M_PI / 2, 0.1}, {0.25, 0.02, -M_PI / 2, 0.4}, {0.1, 0.06, M_PI / 2, -0.3}},
                                Eigen::Vector3d(0.04, 0.03, 0.02),
                                {"j2", "j3"},
                                Sampled(80, 0)));
  const Identifiability& id = a.identifiability;
  EXPECT_EQ(id.columns.size(), 8u);
  EXPECT_EQ(id.rank, 7);
  ASSERT_EQ(id.unidentifiable.size(), 1u);
  for (const Term& t : id.unidentifiable[0].terms) EXPECT_EQ(t.name.substr(0, 3), "j3.") << id.unidentifiable[0].words;
  EXPECT_GE(id.unidentifiable[0].terms.size(), 2u);
}

TEST(Identifiability, CovarianceMatchesTheGaussNewtonInverse) {
  // An independent check of the Ceres covariance plumbing: sigma^2 (J^T J)^-1
  // from the whitened Jacobian (whitening by sigma gives (J^T J)^-1 directly).
  const CalibrationProblem problem = ArmProblem(
      kParallelLinks, Eigen::Vector3d::Zero(), {"j1.a", "j1.offset", "j2.a", "j2.d", "j2.offset"}, Sampled(40, 1e-3));
  const Analysis a = AnalyzeProblem(problem);
  ASSERT_TRUE(a.covariance.ok) << a.covariance.message;
  EXPECT_EQ(a.identifiability.rank, 5);
  const IdentificationJacobian jac = ComputeIdentificationJacobian(problem, problem.initial, problem.parameters);
  const Eigen::MatrixXd expected = (jac.J.transpose() * jac.J).inverse();
  EXPECT_LT((a.covariance.covariance - expected).cwiseAbs().maxCoeff(), 1e-9 * expected.cwiseAbs().maxCoeff());
  EXPECT_FALSE(a.covariance.scaled);  // the noise was stated
  for (int i = 0; i < 5; ++i) EXPECT_NEAR(a.covariance.correlation(i, i), 1.0, 1e-12);
}

TEST(Identifiability, UnstatedNoiseScalesTheCovarianceByTheFittedVariance) {
  ArmOptions o;
  o.noise_m = 2e-3;
  o.noise_stated = false;  // residuals are then in metres
  const CalibrationProblem problem =
      ArmProblem(kParallelLinks, Eigen::Vector3d::Zero(), {"j1.a", "j1.offset", "j2.a", "j2.d", "j2.offset"}, o);
  const AnalyzedRun run = RunAndAnalyze(problem, SilentReporter());
  ASSERT_GE(run.run.best, 0);
  const CovarianceReport& cov = run.at_solution.covariance;
  ASSERT_TRUE(cov.ok);
  EXPECT_TRUE(cov.scaled);
  // sigma^2 = 2 cost / (m - n) estimates the 2 mm noise (per axis, squared).
  EXPECT_NEAR(std::sqrt(cov.variance_factor), 2e-3, 0.3e-3);
  const IdentificationJacobian jac =
      ComputeIdentificationJacobian(problem, run.run.trials[run.run.best].final, problem.parameters);
  const Eigen::MatrixXd expected = cov.variance_factor * (jac.J.transpose() * jac.J).inverse();
  EXPECT_LT((cov.covariance - expected).cwiseAbs().maxCoeff(), 1e-8 * expected.cwiseAbs().maxCoeff());
}

TEST(Identifiability, AutoFixFixesTheDependentValuesAndSolvesFullRank) {
  CalibrationProblem problem =
      ArmProblem(kParallelLinks, Eigen::Vector3d::Zero(), kTwoLinksButTwists, Sampled(40, 1e-4));
  problem.auto_fix = true;
  problem.perturbation.fraction = 0.05;
  problem.perturbation.seed = 3;
  const AnalyzedRun run = RunAndAnalyze(problem, SilentReporter());
  ASSERT_GE(run.run.best, 0);
  ASSERT_EQ(run.auto_fixed.size(), 1u);
  EXPECT_EQ(run.solved_set.NumFree(), 5);
  EXPECT_TRUE(run.at_solution.covariance.ok) << run.at_solution.covariance.message;
  EXPECT_EQ(run.at_solution.covariance.parameters.size(), 5u);
  // Fitting the noisy data leaves the residual at the noise level.
  EXPECT_LT(run.run.trials[run.run.best].after.all.rms_m, 3e-4);
}

TEST(Identifiability, BaseEstimatesLandOnTheirTruthEquivalents) {
  // Truth has d1 and d2 off by 3 and 2 mm; only their sum is seen. With d2
  // fixed at its nominal value, d1 must absorb d2's error: it lands on
  // d1* + (d2* - d2_nominal), the truth-equivalent, not on d1*.
  ArmOptions o;
  o.truth = {{0.301, 0.103, 0, 0.01}, {0.199, 0.052, 0, -0.02}};
  CalibrationProblem problem = ArmProblem(kParallelLinks, Eigen::Vector3d::Zero(), kTwoLinksButTwists, o);
  problem.auto_fix = true;
  problem.analysis.prefer = {"j1.d"};
  const AnalyzedRun run = RunAndAnalyze(problem, SilentReporter(), false);
  ASSERT_GE(run.run.best, 0);
  ASSERT_EQ(run.auto_fixed, std::vector<std::string>{"j2.d"});
  const ParameterValues& solution = run.run.trials[run.run.best].final;
  const Identifiability& id = run.at_solution.identifiability;
  const TruthEquivalentResult te = TruthEquivalent(problem, problem.parameters, id, *TruthValues(problem), solution);
  const std::vector<double>& eq = te.values;
  EXPECT_LT(te.model_error_rms_m, 1e-9);  // the model holds the truth: only noise left
  ASSERT_EQ(eq.size(), id.base.size());
  const std::vector<double> values = CoordinateValues(problem.layout, solution, problem.initial);
  for (size_t k = 0; k < id.base.size(); ++k) {
    const FreeColumn& b = id.columns[id.base[k]];
    EXPECT_NEAR(values[b.index], eq[k], 1e-7) << b.name;
    if (b.name == "j1.d") {
      EXPECT_NEAR(eq[k], 0.103 + 0.002, 1e-12);
    }
  }
}

TEST(Identifiability, PriorSigmaScalingNeedsEveryPrior) {
  CalibrationProblem problem = ArmProblem(kParallelLinks, Eigen::Vector3d::Zero(), {"j1.a", "j2.a"}, Sampled(20, 0));
  const Coordinate j1a = MatchParameters(problem.layout, "j1.a").at(0);
  problem.parameters.prior[j1a.block][j1a.index] = {true, problem.initial[j1a.block][j1a.index], 0.001};
  problem.analysis.scaling = ColumnScaling::kPriorSigma;
  try {
    AnalyzeProblem(problem);
    FAIL() << "expected an error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("missing: j2.a"), std::string::npos) << e.what();
  }
}

TEST(Identifiability, NoFreeValueOnAnyMeasuredPathIsAClearError) {
  // A frame beside the arm is on no measured path: nothing to analyse or solve.
  const CalibrationProblem problem = ArmProblem(kParallelLinks, Eigen::Vector3d::Zero(), {"aside.tx"});
  for (int k = 0; k < 2; ++k) {
    try {
      if (k == 0) AnalyzeProblem(problem);
      if (k == 1) RunAndAnalyze(problem, SilentReporter());
      FAIL() << "expected an error";
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find("no free parameter is read by any dataset"), std::string::npos) << e.what();
    }
  }
}

TEST(Identifiability, OnlyUnseenFreeValuesGiveRankZero) {
  // The tip sits at its frame's origin: turning the frame moves no point.
  CalibrationProblem problem = ArmProblem(kParallelLinks, Eigen::Vector3d::Zero(), {"tip.rx"});
  const Analysis a = AnalyzeProblem(problem);
  EXPECT_EQ(a.identifiability.rank, 0);
  ASSERT_EQ(a.identifiability.unidentifiable.size(), 1u);
  EXPECT_NE(a.identifiability.unidentifiable[0].words.find("tip.rx is not seen at all"), std::string::npos);
}

// The seed's 48-parameter problem: rank and the unseen combination, checked
// against finite differences of the residuals, independent of the autodiff
// Jacobian the analysis uses.
TEST(Identifiability, SeedProblemHasOneUnseenCombinationOnTheLastLink) {
  CalibrationProblem problem = LoadJob(Source("examples/seed1/exp1.json"), SilentReporter());
  problem.analysis.coefficient_cutoff = 0;  // keep every term for the numeric check
  const Analysis a = AnalyzeProblem(problem);
  const Identifiability& id = a.identifiability;
  ASSERT_EQ(id.columns.size(), 48u);
  EXPECT_EQ(id.rank, 47);
  ASSERT_EQ(id.unidentifiable.size(), 1u);
  const Combination& c = id.unidentifiable[0];
  // Only the last link's values carry weight (the rest is round-off).
  for (const Term& t : c.terms) {
    if (t.name.rfind("r_wrist_yaw.", 0) != 0) {
      EXPECT_LT(std::abs(t.coefficient), 1e-6) << t.name;
    }
  }
  EXPECT_NEAR(Coefficient(c, "r_wrist_yaw.alpha"), 1.0, 1e-12);
  EXPECT_TRUE(a.covariance.ok);
  EXPECT_EQ(a.covariance.parameters.size(), 47u);

  const auto* builder = dynamic_cast<const PointPathBuilder*>(problem.datasets[0].builder.get());
  ASSERT_NE(builder, nullptr);
  // Move along the combination (physical units) by t and along a single
  // identifiable value by the same t: the first changes the fit only at second
  // order.
  auto residual_change = [&](const std::vector<Term>& direction, double t) {
    ParameterValues moved = problem.initial;
    for (const Term& term : direction) {
      const Coordinate x = MatchParameters(problem.layout, term.name).at(0);
      moved[x.block][x.index] += t * term.coefficient;
    }
    double change = 0;
    for (const PointSample& s : builder->samples()) {
      change = std::max(change,
                        (builder->EndPoint(DatasetView(problem, 0, moved), s.q) -
                         builder->EndPoint(DatasetView(problem, 0, problem.initial), s.q))
                            .norm());
    }
    return change;
  };
  const double t = 1e-3;
  const double unseen = residual_change(c.terms, t);
  const double seen = residual_change({{"r_wrist_yaw.alpha", 1.0}}, t);
  EXPECT_GT(seen, 1e-5);           // alpha alone moves the fingertip (~ t * 2 cm)
  EXPECT_LT(unseen, 1e-2 * seen);  // the combination only at second order (~ t^2 * 2 cm)
}

// The whitened measurement residuals at `values`.
Eigen::VectorXd Residuals(const CalibrationProblem& problem, ParameterValues values) {
  const Assembly a = Assemble(problem, problem.parameters, &values, AssemblyOptions::DataAlone());
  ceres::Problem::EvaluateOptions options;
  options.residual_blocks = a.measurements;
  double cost = 0;
  std::vector<double> r;
  a.problem->Evaluate(options, &cost, &r, nullptr, nullptr);
  return Eigen::Map<Eigen::VectorXd>(r.data(), static_cast<Eigen::Index>(r.size()));
}

// |r(x + t v) - r(x)| / |r(x + t/2 v) - r(x)|: about 4 when v changes the
// residuals only at second order (a combination the data cannot see), about
// 2 when it changes them at first order.
double StepRatio(const CalibrationProblem& problem, const ParameterValues& at, const std::vector<Term>& v, double t) {
  auto moved = [&](double step) {
    ParameterValues x = at;
    for (const Term& term : v) {
      const Coordinate c = MatchParameters(problem.layout, term.name).at(0);
      x[c.block][c.index] += step * term.coefficient;
    }
    return x;
  };
  const Eigen::VectorXd r0 = Residuals(problem, at);
  return (Residuals(problem, moved(t)) - r0).norm() / (Residuals(problem, moved(t / 2)) - r0).norm();
}

TEST(Identifiability, ThePrintedCombinationIsUnseenToFirstOrder) {
  // Seed 1, Exp 1 at the nominal values and Exp 3 at its solution: stepping
  // along the combination the analysis prints (cutoff applied in scaled units)
  // changes the residuals at second order only. A negative control drops the
  // smallest printed term: the change becomes first order.
  for (const char* file : {"examples/seed1/exp1.json", "examples/seed1/exp3.json"}) {
    const CalibrationProblem problem = LoadJob(Source(file), SilentReporter());
    Identifiability id;
    ParameterValues at = problem.initial;
    if (std::string(file).find("exp3") != std::string::npos) {
      const AnalyzedRun run = RunAndAnalyze(problem, SilentReporter(), false);
      ASSERT_GE(run.run.best, 0);
      id = run.at_solution.identifiability;
      at = run.run.trials[run.run.best].final;
    } else {
      id = AnalyzeProblem(problem).identifiability;
    }
    ASSERT_EQ(id.unidentifiable.size(), 1u) << file;
    const std::vector<Term>& v = id.unidentifiable[0].terms;
    ASSERT_GE(v.size(), 4u) << id.unidentifiable[0].words;  // alpha, offset, d and a of the last link
    EXPECT_GT(StepRatio(problem, at, v, 0.01), 3.5) << file << ": " << id.unidentifiable[0].words;
    const std::vector<Term> truncated(v.begin(), v.end() - 1);
    EXPECT_LT(StepRatio(problem, at, truncated, 0.01), 3.0) << file << ": without " << v.back().name;
  }
}

TEST(Identifiability, ARunMakesOneRankDecision) {
  // The rank and base set found at the initial values are the ones reported at
  // the solution, even where the solution's singular values differ.
  CalibrationProblem problem = LoadJob(Source("examples/seed1/exp1.json"), SilentReporter());
  problem.auto_fix = true;
  const AnalyzedRun run = RunAndAnalyze(problem, SilentReporter(), false);
  ASSERT_GE(run.run.best, 0);
  EXPECT_EQ(run.at_solution.identifiability.rank, run.before.rank);
  EXPECT_EQ(run.at_solution.identifiability.base, run.before.base);
  EXPECT_EQ(run.at_solution.identifiability.rank_decided_at, "initial values");
  ASSERT_EQ(run.auto_fixed.size(), 1u);
  EXPECT_EQ(run.at_solution.identifiability.dependents.at(0).name, run.auto_fixed[0]);
}

TEST(Identifiability, TheRankCannotFlipBetweenTheStartAndTheSolution) {
  // Seed 2's neck and camera: at the CAD values 8 directions are singular and
  // auto_fix holds 8 values; at the solution two of them sit just above the
  // tolerance. The job's one decision holds: rank 42 of 50 everywhere (it once
  // said 44 at the solution, with 8 values fixed).
  RegisterHandEyeEvaluationJobBlock();  // the job's "evaluation" block, as calib registers it
  const CalibrationProblem problem = LoadJob(Source("examples/seed2/exp1.json"), SilentReporter());
  const AnalyzedRun run = RunAndAnalyze(problem, SilentReporter(), false);
  ASSERT_GE(run.run.best, 0);
  const Identifiability& at = run.at_solution.identifiability;
  EXPECT_EQ(at.rank, run.before.rank);
  EXPECT_EQ(static_cast<size_t>(at.rank) + run.auto_fixed.size(), at.columns.size());
  EXPECT_EQ(at.unidentifiable.size(), run.auto_fixed.size());
  std::vector<std::string> dependent;
  for (const DependentParameter& d : at.dependents) dependent.push_back(d.name);
  EXPECT_EQ(dependent, run.auto_fixed);
}

TEST(Identifiability, IndicesOfARankDeficientSetAreZeroByRank) {
  // O1 and O5 of a set below full rank are 0, even when round-off leaves the
  // smallest singular value above 0.
  Eigen::VectorXd s(3);
  s << 2.0, 1.0, 1e-14;
  const ObservabilityIndices deficient = ComputeIndices(s, 10, 2);
  EXPECT_EQ(deficient.O1, 0.0);
  EXPECT_EQ(deficient.O5, 0.0);
  EXPECT_DOUBLE_EQ(deficient.O3, 1e-14);
  const ObservabilityIndices full = ComputeIndices(s, 10, 3);
  EXPECT_GT(full.O1, 0.0);
  EXPECT_GT(full.O5, 0.0);
}

}  // namespace
}  // namespace calib
