// Closed-loop contacts: the contact residual's Jacobian (against numeric
// differences and autodiff of the whole chain), the loader's errors, the
// simulator (every sample holds its contact under the truth), and the
// physics of the kind: the touched link's four DH values are a gauge of the
// unknown contacts (held at nominal, the truth's geometry is still fitted
// exactly), the analysis names the combinations the unknown contacts hide,
// and open + closed data together recover the truth.
#include <ceres/ceres.h>
#include <ceres/gradient_checker.h>
#include <gtest/gtest.h>

#include <cmath>
#include <nlohmann/json.hpp>
#include <random>
#include <sstream>

#include "calib/analysis/analysis.h"
#include "calib/analysis/monte_carlo.h"
#include "calib/engine/job.h"
#include "calib/engine/solve.h"
#include "datasets/closed_loop/closed_loop_dataset.h"
#include "datasets/dataset.h"
#include "datasets/io/robot_io.h"
#include "datasets/skin_touch/self_touch_simulator.h"
#include "models/base/errors.h"
#include "tests/job_fixture.h"
#include "tests/monte_carlo_check.h"
#include "tests/path_costs.h"
#include "tests/test_util.h"

namespace calib {
namespace {

using test::ReadText;
using test::ScratchDir;
using test::Source;
using test::WriteFile;

const RobotModel& Icub() {
  static const RobotModel m = LoadRobotModel(Source("models/robots/icub_v1.json"));
  return m;
}

std::shared_ptr<const KinematicPath> SelfTouchPath() {
  return ClosedLoopPath(Icub(), "l_wrist_prosup", "", "r_index_tip");
}

TEST(ContactCost, JacobianEqualsDifferencesAndAutodiff) {
  const auto path = SelfTouchPath();
  std::mt19937_64 rng(4);
  std::uniform_real_distribution<double> angle(-1.2, 1.2), u(-0.03, 0.03);
  Eigen::Matrix3d W;
  W << 1500, 20, 0, 0, 1300, -10, 5, 0, 1100;
  for (int trial = 0; trial < 10; ++trial) {
    std::vector<double> q(Icub().variables.size());
    for (double& x : q) x = trial == 0 ? 0.0 : angle(rng);
    std::vector<std::vector<double>> values = path->BlockValues(Icub());
    for (size_t k = 0; k < values.size(); ++k) {
      if (values[k].size() == 4 && Icub().Block(path->blocks()[k]).kind == ParameterBlock::kJoint) {
        for (double& x : values[k]) x += u(rng);
      }
    }
    values.push_back({0.02, -0.05, 0.1});  // the contact
    const Eigen::Vector3d offset(1e-3, -2e-3, 5e-4);
    const auto cost = test::ContactCost(path, q, offset, W);
    ceres::CostFunction& fast = *cost;
    const auto reference = test::ContactCost(path, q, offset, W, Derivatives::kChainAutodiff);
    std::vector<const double*> params;
    for (const auto& v : values) params.push_back(v.data());
    // Against numeric differences (Ceres' GradientChecker).
    double scale = 0, worst = 0;
    const ceres::GradientChecker::ProbeResults results = test::ProbeAgainstNumeric(fast, params, &scale, &worst);
    EXPECT_GT(scale, 100.0);
    EXPECT_LT(worst, 1e-6 * scale) << "trial " << trial << ": " << results.error_log;
    // Against autodiff of the same equation over the whole chain.
    const int n = static_cast<int>(values.size());
    std::vector<std::vector<double>> ja(n), jb(n);
    std::vector<double*> pa, pb;
    for (int k = 0; k < n; ++k) {
      ja[k].assign(3 * values[k].size(), 0.0);
      jb[k].assign(3 * values[k].size(), 0.0);
      pa.push_back(ja[k].data());
      pb.push_back(jb[k].data());
    }
    double ra[3], rb[3];
    ASSERT_TRUE(fast.Evaluate(params.data(), ra, pa.data()));
    ASSERT_TRUE(reference->Evaluate(params.data(), rb, pb.data()));
    for (int i = 0; i < 3; ++i) EXPECT_NEAR(ra[i], rb[i], 1e-9);
    for (int k = 0; k < n; ++k) {
      for (size_t i = 0; i < ja[k].size(); ++i) EXPECT_NEAR(ja[k][i], jb[k][i], 1e-9 * scale);
    }
    // d r / d c = -W.
    for (int r = 0; r < 3; ++r) {
      for (int c = 0; c < 3; ++c) EXPECT_DOUBLE_EQ(ja[n - 1][3 * r + c], -W(r, c));
    }
  }
}

// A small closed-loop dataset written by the test: two groups.
std::filesystem::path WriteDataset(const std::string& name,
                                   const std::string& groups_json,
                                   const std::string& rows = "contact_01\ncontact_01\ncontact_02\n") {
  const auto dir = ScratchDir(name);
  std::string csv;
  for (const std::string& h : JointHeader(Icub())) csv += h + ",";
  csv += "group\n";
  double angle = 0.3;
  std::stringstream in(rows);
  for (std::string g; std::getline(in, g);) {
    std::vector<double> q;
    for (const Variable& v : Icub().variables) q.push_back(0.5 * (v.lower + v.upper));
    q[Icub().VariableIndex("l_elbow")] = angle;
    std::vector<std::string> cells;
    AppendJointCells(q, &cells);
    for (const std::string& c : cells) csv += c + ",";
    csv += g + "\n";
    angle += 0.1;
  }
  WriteFile(dir / "samples.csv", csv);
  WriteFile(dir / "dataset.json",
            R"({"kind": "closed_loop", "touched_link": "l_wrist_prosup",
    "touching_frame": "r_index_tip", "samples": "samples.csv", "position_sigma_m": 0.001)" +
                groups_json + "}");
  return dir / "dataset.json";
}

std::string LoadError(const std::filesystem::path& file) {
  try {
    LoadClosedLoopDataset(file, Icub());
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

TEST(ClosedLoopDataset, LoadsGroupsAndStartsUnlistedOnesAtTheNominalMean) {
  const ClosedLoopDataset ds = LoadClosedLoopDataset(WriteDataset("cl_ok", ""), Icub());
  ASSERT_EQ(ds.groups.size(), 2u);
  EXPECT_EQ(ds.groups[0].name, "contact_01");
  EXPECT_FALSE(ds.groups[0].known);
  ASSERT_EQ(ds.samples.size(), 3u);
  const auto path = SelfTouchPath();
  const Eigen::Vector3d p0 = path->Evaluate(Icub(), ds.samples[0].q.data()).topRightCorner<3, 1>();
  const Eigen::Vector3d p1 = path->Evaluate(Icub(), ds.samples[1].q.data()).topRightCorner<3, 1>();
  EXPECT_LT((ds.groups[0].point - 0.5 * (p0 + p1)).norm(), 1e-12);
}

TEST(ClosedLoopDataset, BadInputNamesTheFileAndField) {
  std::string e = LoadError(WriteDataset("cl_known", R"(, "groups": [{"name": "contact_01", "known": true},
      {"name": "contact_02"}])"));
  EXPECT_NE(e.find("groups[0].point: a known contact needs its point"), std::string::npos) << e;
  e = LoadError(WriteDataset("cl_unlisted", R"(, "groups": [{"name": "contact_01"}])"));
  EXPECT_NE(e.find("samples.csv"), std::string::npos) << e;
  EXPECT_NE(e.find("'contact_02' is not among the dataset's \"groups\""), std::string::npos) << e;
  e = LoadError(WriteDataset("cl_twice", R"(, "groups": [{"name": "contact_01"}, {"name": "contact_01"}])"));
  EXPECT_NE(e.find("listed twice"), std::string::npos) << e;
  e = LoadError(WriteDataset("cl_empty", R"(, "groups": [{"name": "contact_01"}, {"name": "contact_02"},
      {"name": "contact_03"}])"));
  EXPECT_NE(e.find("'contact_03' has no samples"), std::string::npos) << e;
  e = LoadError(WriteDataset("cl_key", R"(, "groups": [{"name": "contact_01", "pont": [0, 0, 0]}])"));
  EXPECT_NE(e.find("pont"), std::string::npos) << e;
  e = LoadError(WriteDataset("cl_nan", R"(, "groups": [{"name": "contact_01", "point": [0, 0, 20]}])"));
  EXPECT_NE(e.find("groups[0].point"), std::string::npos) << e;
}

// Simulated touches with noise-free encoders, from `seed`, `held_out` of them
// kept for evaluation.
SelfTouchOptions ExactEncoders(uint64_t seed, int held_out) {
  SelfTouchOptions touch;
  touch.seed = seed;
  touch.encoder_sigma_rad = 0;
  touch.num_held_out = held_out;
  return touch;
}

// `groups` contacts, each held exactly (no fingertip scatter) through
// `configurations` configurations.
ClosedLoopOptions HeldContacts(int groups, int configurations) {
  ClosedLoopOptions loop;
  loop.groups = groups;
  loop.configurations = configurations;
  loop.contact_sigma_m = 0;
  return loop;
}

// The simulator's data: every recorded configuration holds its group's true
// contact to within the encoder noise and the stated contact scatter.
TEST(ClosedLoopSimulator, EveryConfigurationHoldsItsContact) {
  const ClosedLoopSimulation sim = SimulateClosedLoop(Icub(), ExactEncoders(3, 5), HeldContacts(4, 5));
  ASSERT_EQ(sim.groups.size(), 4u);
  EXPECT_EQ(sim.held_out.size(), 5u);
  const auto path = ClosedLoopPath(sim.truth, "l_wrist_prosup", "", "r_index_tip");
  for (const ClosedLoopGroup& g : sim.groups) {
    ASSERT_EQ(g.q.size(), 5u);
    double spread = 0;
    for (const std::vector<double>& q : g.q) {
      EXPECT_LT((path->Evaluate(sim.truth, q.data()).topRightCorner<3, 1>() - g.contact).norm(), 1e-5);
      for (size_t v = 0; v < q.size(); ++v) spread = std::max(spread, std::abs(q[v] - g.q[0][v]));
    }
    EXPECT_GT(spread, 0.05) << "the arms move while the contact is held";
    EXPECT_LT((g.taxel_mean - g.contact).norm(), 0.02);  // the skin says roughly where
  }
}

// The seed's chain but the touched link (l_wrist_prosup), whose values the contact points take.
const std::vector<std::string> kFree(IcubSelfTouchJoints().begin() + 1, IcubSelfTouchJoints().end());

// kFree and the touched link.
std::vector<std::string> FreeWithTheTouchedLink() {
  std::vector<std::string> free = kFree;
  free.push_back("l_wrist_prosup");
  return free;
}

CalibrationProblem BundledJob(const std::string& robot, const std::vector<std::string>& free, bool with_open) {
  test::JobBuilder job(robot);
  job.Dataset("closed_loop", Source("datasets/data/icub_closed_loop/dataset.json"), {{"name", "closed"}});
  if (with_open) job.Dataset("skin_touch", Source("datasets/data/icub_selftouch/dataset.json"), {{"name", "open"}});
  job.Free(free).Set("identifiability", {{"auto_fix", true}});
  return LoadJob(job.Write(ScratchDir("cl_job")), SilentReporter());
}

// The touched link's DH values are the gauge of unknown contacts: with that
// link moved to its nominal values and every other value true, noise-free
// closed-loop data are fitted exactly by moving the contacts alone; the
// nominal robot is not (a negative control).
TEST(ClosedLoopPhysics, TheTouchedLinkIsTheGaugeOfUnknownContacts) {
  const SelfTouchOptions touch = ExactEncoders(5, 0);
  const ClosedLoopSimulation sim = SimulateClosedLoop(Icub(), touch, HeldContacts(8, 6));
  RobotModel gauge = sim.truth;
  const int j = gauge.JointIndex("l_wrist_prosup");
  gauge.joints[j].p = Icub().joints[j].p;
  ASSERT_GT((Eigen::Map<const Eigen::Vector4d>(sim.truth.joints[j].p.data()) -
             Eigen::Map<const Eigen::Vector4d>(Icub().joints[j].p.data()))
                .norm(),
            1e-4);
  auto fit = [&](const RobotModel& robot) {
    std::vector<ContactGroup> groups;
    std::vector<ContactSample> samples;
    for (size_t g = 0; g < sim.groups.size(); ++g) {
      groups.push_back({"contact_" + std::to_string(g), sim.groups[g].taxel_mean, false});
      for (const std::vector<double>& q : sim.groups[g].q) {
        ContactSample s;
        s.q = q;
        s.group = static_cast<int>(g);
        s.noise = NoiseModel::Isotropic(1e-3);
        samples.push_back(s);
      }
    }
    auto model = std::make_shared<RobotModel>(robot);
    std::shared_ptr<const ProblemBuilder> builder = MakeClosedLoopBuilder(
        ClosedLoopPath(robot, "l_wrist_prosup", "", "r_index_tip"), groups, samples, LossOptions());
    std::vector<Dataset> datasets;
    datasets.push_back(InMemoryDataset("closed", builder));
    CalibrationProblem p = MakeProblem(model, std::move(datasets));
    EXPECT_EQ(p.parameters.NumFree(), 3 * 8) << "unknown contacts are free by default, the robot is not";
    p.solver.function_tolerance = 1e-16;
    p.solver.parameter_tolerance = 1e-16;
    const RunResult r = calib::Run(p, p.parameters, SilentReporter());
    EXPECT_GE(r.best, 0);
    return r.trials[0].after.all.max_m;
  };
  EXPECT_LT(fit(gauge), 2 * touch.position_tolerance_m);  // to the simulator's IK tolerance (1 um)
  EXPECT_GT(fit(Icub()), 1e-3);                           // the nominal geometry does not close the loops
}

// Closed loop alone on the bundled data (30 contacts x 10 configurations):
// the fit goes below the stated noise along weakly identifiable directions,
// and the solve and the analysis say so.
TEST(ClosedLoopPhysics, ClosedLoopAloneFitsTheNoiseAndIsToldSo) {
  const CalibrationProblem p = BundledJob(Source("models/robots/icub_v1.json"), kFree, false);
  const AnalyzedRun run = RunAndAnalyze(p, SilentReporter(), false);
  ASSERT_GE(run.run.best, 0);
  const TrialResult& t = run.run.trials[run.run.best];
  EXPECT_LT(t.variance_factor, kOverfitVarianceFactor);
  EXPECT_NE(t.diagnosis.find("below the stated noise"), std::string::npos) << t.diagnosis;
  EXPECT_FALSE(run.at_solution.identifiability.weakly_identifiable.empty());
}

// Freeing the touched link with unknown contacts: the analysis names the
// combinations of that link's values and every contact it cannot see.
TEST(ClosedLoopPhysics, TheAnalysisNamesWhatUnknownContactsHide) {
  const CalibrationProblem p = BundledJob(Source("models/robots/icub_v1.json"), FreeWithTheTouchedLink(), false);
  const Analysis a = AnalyzeAt(p, p.initial, p.parameters);
  const Identifiability& id = a.identifiability;
  EXPECT_EQ(static_cast<int>(id.columns.size()), 48 + 90);
  EXPECT_EQ(static_cast<int>(id.columns.size()) - id.rank, 3);
  int touched_with_contacts = 0;
  for (const auto& c : id.unidentifiable) {
    bool touched = false, contacts = false;
    for (const Term& term : c.terms) {
      touched |= term.name.rfind("l_wrist_prosup.", 0) == 0;
      contacts |= term.name.rfind("contact_", 0) == 0;
    }
    touched_with_contacts += touched && contacts;
  }
  EXPECT_EQ(touched_with_contacts, 2) << "a and d of the touched link move with every contact";
}

// Open and closed loop together, on the same true robot: the truth is found.
TEST(ClosedLoopPhysics, OpenAndClosedTogetherRecoverTheTruth) {
  const CalibrationProblem p = BundledJob(Source("models/robots/icub_v1.json"), FreeWithTheTouchedLink(), true);
  const AnalyzedRun run = RunAndAnalyze(p, SilentReporter(), false);
  ASSERT_GE(run.run.best, 0);
  const TrialResult& t = run.run.trials[run.run.best];
  EXPECT_GT(t.before.held_out.mean_m, 0.008);
  EXPECT_LT(t.after.held_out.mean_m, 0.0012);
  ASSERT_EQ(t.after.per_dataset.size(), 2u);
  // What each dataset adds: without the closed loops their 90 contact values
  // are unseen (the robot's 47 identifiable values remain); without the skin
  // touches the touched link's a and d are lost into the contacts (the gauge).
  const Identifiability& id = run.at_solution.identifiability;
  const std::vector<DatasetContribution> cs = DatasetContributions(p, t.final, p.parameters, id);
  ASSERT_EQ(cs.size(), 2u);
  EXPECT_EQ(cs[0].name, "closed");
  EXPECT_EQ(cs[0].rank_without, static_cast<int>(id.base.size()) - 90);
  EXPECT_EQ(cs[1].name, "open");
  EXPECT_EQ(cs[1].rank_without, static_cast<int>(id.base.size()) - 2);
  EXPECT_FALSE(std::isfinite(cs[1].volume_ratio));
}

}  // namespace
}  // namespace calib

namespace calib {
namespace {

// `calib evaluate`: the model calibrated on the open-loop data (Exp 1) scores
// better on the closed-loop data of the same robot than the nominal model;
// the contacts are fitted with the model held; bad input exits 2.
TEST(EvaluateCommand, ACalibratedModelScoresBetterOnNewDataThanTheNominal) {
  const auto dir = ScratchDir("evaluate");
  ASSERT_EQ(test::Calib("run --quiet " + Source("examples/seed1/exp1.json") + " --out " + (dir / "exp1").string()).code,
            0);
  const std::string data = Source("datasets/data/icub_closed_loop/dataset.json");
  const test::Output calibrated = test::Calib("evaluate --quiet " + (dir / "exp1" / "robot.json").string() + " " +
                                              data + " --out " + (dir / "a").string());
  ASSERT_EQ(calibrated.code, 0) << calibrated.text;
  const test::Output nominal = test::Calib("evaluate --quiet " + Source("models/robots/icub_v1.json") + " " + data +
                                           " --out " + (dir / "b").string());
  ASSERT_EQ(nominal.code, 0) << nominal.text;
  const nlohmann::json a = nlohmann::json::parse(ReadText(dir / "a" / "evaluation.json"));
  const nlohmann::json b = nlohmann::json::parse(ReadText(dir / "b" / "evaluation.json"));
  EXPECT_EQ(a["own_values_fitted"], 90);  // 30 contacts
  EXPECT_EQ(a["metrics"]["count"], 300);
  EXPECT_LT(a["metrics"]["mean_m"].get<double>(), 0.5 * b["metrics"]["mean_m"].get<double>());
  EXPECT_LT(a["metrics"]["held_out"]["mean_m"].get<double>(), 0.2 * b["metrics"]["held_out"]["mean_m"].get<double>());
  EXPECT_LT(a["variance_factor"].get<double>(), 2.0);
  EXPECT_GT(b["variance_factor"].get<double>(), 10.0);
  EXPECT_TRUE(std::filesystem::exists(dir / "a" / "residuals.csv"));
  // A dataset file without a kind.
  WriteFile(dir / "nokind.json", R"({"samples": "x.csv"})");
  const test::Output bad = test::Calib("evaluate " + Source("models/robots/icub_v1.json") + " " +
                                       (dir / "nokind.json").string() + " --out " + (dir / "c").string());
  EXPECT_EQ(bad.code, 2) << bad.text;
  EXPECT_NE(bad.text.find("nokind.json: kind"), std::string::npos) << bad.text;
  EXPECT_FALSE(std::filesystem::exists(dir / "c"));
}

}  // namespace
}  // namespace calib

namespace calib {
namespace {

// An analytic case of what a dataset adds: the same data given twice. Without
// either copy J^T J halves, so every standard deviation grows by sqrt(2) and
// the confidence volume by sqrt(2)^n.
TEST(DatasetContributions, TheSameDataTwiceGiveSqrtTwoPerParameter) {
  const auto dir = ScratchDir("twice");
  const std::string data = Source("datasets/data/icub_selftouch/dataset.json");
  const auto job = test::JobBuilder(Source("models/robots/icub_v1.json"))
                       .Dataset("skin_touch", data, {{"name", "a"}})
                       .Dataset("skin_touch", data, {{"name", "b"}})
                       .Free({"r_elbow", "r_wrist_pitch", "l_elbow"})
                       .Write(dir);
  const CalibrationProblem p = LoadJob(job, SilentReporter());
  const Analysis a = AnalyzeAt(p, p.initial, p.parameters);
  const std::vector<DatasetContribution> cs = DatasetContributions(p, p.initial, p.parameters, a.identifiability);
  ASSERT_EQ(cs.size(), 2u);
  const int n = static_cast<int>(a.identifiability.base.size());
  ASSERT_EQ(n, 12);
  for (const DatasetContribution& c : cs) {
    EXPECT_EQ(c.rank_without, n);
    EXPECT_NEAR(c.volume_ratio_per_parameter, std::sqrt(2.0), 1e-9);
    EXPECT_NEAR(std::log(c.volume_ratio), 0.5 * n * std::log(2.0), 1e-7);
  }
}

}  // namespace
}  // namespace calib

namespace calib {
namespace {

// Monte Carlo against the Cramer-Rao bound on open + closed loop together
// (the closed loops resampled through their offsets): the covariance of the
// 137 identifiable values, contacts included, tells the truth.
TEST(ClosedLoopMonteCarlo, OpenAndClosedMatchTheCramerRaoBound) {
  // The closed loops state one total sigma (contact scatter and encoders);
  // the skin touches get theirs too (their position_sigma_m, as sigma_m),
  // so that draws of point noise alone are the whole noise.
  const nlohmann::json open =
      nlohmann::json::parse(test::ReadText(Source("datasets/data/icub_selftouch/dataset.json")));
  nlohmann::json mix = nlohmann::json::parse(test::ReadText(Source("examples/closed_loop/mix.json")));
  mix["robot"] = Source("models/robots/icub_v1.json");
  mix["datasets"][0]["path"] = Source("datasets/data/icub_selftouch/dataset.json");
  mix["datasets"][0]["sigma_m"] = open["position_sigma_m"];
  mix["datasets"][1]["path"] = Source("datasets/data/icub_closed_loop/dataset.json");
  const std::filesystem::path file = test::ScratchDir("closed_loop_mc") / "mix.json";
  test::WriteFile(file, mix.dump());
  const CalibrationProblem job = LoadJob(file, SilentReporter());
  MonteCarloOptions o;
  o.draws = 60;
  o.seed = 3;
  o.threads = 2;
  test::ExpectNeesInBand(job, o, 137);
}

}  // namespace
}  // namespace calib
