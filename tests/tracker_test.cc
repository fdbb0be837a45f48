// The laser-tracker scenario and the solver's diagnosis: the simulated noise
// is what the scenario states (15 um + 6 um/m per measurement, weighted so),
// the bundled example (tracker 3 m away, its frame starting at the identity)
// is recovered to the noise floor with dogleg, and Levenberg-Marquardt's local
// minimum from that start is called one, with what to change.
#include <ceres/ceres.h>
#include <gtest/gtest.h>

#include <cmath>

#include "calib/analysis/analysis.h"
#include "calib/engine/job.h"
#include "calib/engine/solve.h"
#include "datasets/io/robot_io.h"
#include "datasets/position/tracker_simulator.h"
#include "models/base/errors.h"
#include "problems/point/point_kind.h"
#include "tests/test_util.h"

namespace calib {
namespace {

using test::Source;

const RobotModel& Ur5() {
  static const RobotModel m = LoadRobotModel(Source("models/robots/ur5_tracker.json"));
  return m;
}

ScenarioOptions Options(const nlohmann::json& own, int samples) {
  ScenarioOptions o;
  o.samples = samples;
  o.held_out = 10;
  o.options = own;
  o.options_file = "scenario.json";
  return o;
}

TEST(TrackerScenario, OptionsAreCheckedStrictly) {
  try {
    TrackerScenario::FromOptions(Options({{"noise_um", 15}}, 10));
    FAIL() << "an unknown key was accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("scenario.json"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("noise_um"), std::string::npos) << e.what();
  }
  EXPECT_THROW(TrackerScenario::FromOptions(Options({{"noise_m", 0}, {"noise_per_m", 0}}, 10)), InputError);
  EXPECT_THROW(
      TrackerScenario::FromOptions(Options({{"workspace_min", {0, 0, 1}}, {"workspace_max", {1, 1, 0.5}}}, 10)),
      InputError);
  EXPECT_THROW(TrackerScenario::FromOptions(Options({{"tracker_distance_m", -1}}, 10)), InputError);
}

TEST(TrackerScenario, ARobotWithoutTheFramesDoesNotFit) {
  const RobotModel icub = LoadRobotModel(Source("models/robots/icub_v1.json"));
  try {
    SimulateTracker(icub, TrackerScenario::FromOptions(Options(nlohmann::json::object(), 5)), SilentReporter());
    FAIL() << "a robot without a reflector frame was accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("does not fit the tracker scenario"), std::string::npos) << e.what();
  }
}

// The measurement noise against the truth: (p - p_true) / sigma_i is unit
// Gaussian per axis, sigma_i = noise_m + noise_per_m * range; the weights make
// the residual / position_sigma_m * sqrt(weight) the same thing.
TEST(TrackerScenario, NoiseIsWhatTrackersStateAndWeighted) {
  const TrackerScenario s = TrackerScenario::FromOptions(Options({{"tracker_distance_m", 3.0}}, 3000));
  const TrackerSimulation sim = SimulateTracker(Ur5(), s, SilentReporter());
  ASSERT_EQ(sim.samples.size(), 3000u);
  const auto path = FramePath(Ur5(), "tracker", "reflector");
  double sum_sq = 0, sum_weighted_sq = 0;
  for (const PositionSample& m : sim.samples) {
    const Eigen::Vector3d truth = path->Evaluate(sim.truth, m.q.data()).topRightCorner<3, 1>();
    const double sigma = s.noise_m + s.noise_per_m * truth.norm();
    EXPECT_NEAR(m.weight, std::pow(sim.position_sigma_m / sigma, 2), 1e-9);
    sum_sq += (m.p - truth).squaredNorm() / (sigma * sigma);
    sum_weighted_sq += m.weight * (m.p - truth).squaredNorm() / (sim.position_sigma_m * sim.position_sigma_m);
    // The workspace box holds the reflector.
    const Eigen::Vector3d root =
        FramePath(Ur5(), "root", "reflector")->Evaluate(sim.truth, m.q.data()).topRightCorner<3, 1>();
    for (int i = 0; i < 3; ++i) {
      EXPECT_GE(root[i], s.workspace_min[i]);
      EXPECT_LE(root[i], s.workspace_max[i]);
    }
  }
  const int n = 3 * 3000;
  // chi^2 with n degrees of freedom: mean n, std sqrt(2n) (~1.5 % of n).
  EXPECT_NEAR(sum_sq / n, 1.0, 5 * std::sqrt(2.0 / n));
  EXPECT_NEAR(sum_weighted_sq / n, 1.0, 5 * std::sqrt(2.0 / n));
  EXPECT_GT(sim.mean_range_m, 2.0);  // the tracker stands ~3 m away
  EXPECT_LT(sim.mean_range_m, 4.0);
}

// The bundled example. The registration guessed from the nominal model
// (Umeyama) takes the start from metres to millimetres, and both trust
// regions reach the noise floor from there. From the identity registration
// itself (3 m off), a start either reaches the floor with nothing to say, or
// its diagnosis names why it did not (a local minimum far above the noise,
// the iteration budget spent while the cost still falls) with the other
// strategy to try; on these data not both reach the floor.
TEST(TrackerExample, BothReachTheNoiseFloorAndALocalMinimumIsCalledOne) {
  const CalibrationProblem guessed = LoadJob(Source("examples/tracker/ur5_tracker.json"), SilentReporter());
  ASSERT_EQ(guessed.initial_guesses.size(), 1u);
  EXPECT_NE(guessed.initial_guesses[0].find("frame 'tracker' registered to the nominal model"), std::string::npos);
  for (const char* strategy : {"dogleg", "levenberg_marquardt"}) {
    CalibrationProblem p = guessed;
    p.solver.trust_region_strategy = *TrustRegionNames().Find(strategy);
    const AnalyzedRun run = RunAndAnalyze(p, SilentReporter(), false);
    ASSERT_GE(run.run.best, 0) << strategy;
    const TrialResult& t = run.run.trials[run.run.best];
    EXPECT_LT(t.before.held_out.mean_m, 0.05) << strategy;
    EXPECT_LT(t.after.held_out.mean_m, 3 * 33e-6) << strategy;
    EXPECT_TRUE(t.diagnosis.empty()) << strategy << ": " << t.diagnosis;
  }
  // The identity start: the model's own values.
  CalibrationProblem job = guessed;
  const ParameterValues nominal = job.model->Values();
  for (size_t b = 0; b < nominal.size(); ++b) job.initial[b] = nominal[b];
  int floor = 0;
  for (const char* strategy : {"dogleg", "levenberg_marquardt"}) {
    CalibrationProblem p = job;
    p.solver.trust_region_strategy = *TrustRegionNames().Find(strategy);
    const AnalyzedRun run = RunAndAnalyze(p, SilentReporter(), false);
    const TrialResult& t = run.run.trials[run.run.best >= 0 ? run.run.best : 0];
    EXPECT_GT(t.before.held_out.mean_m, 1.0) << strategy;  // metres off at the start
    const std::string other = std::string(strategy) == "dogleg" ? "\"levenberg_marquardt\"" : "\"dogleg\"";
    if (t.converged && t.variance_factor < 1.25) {
      ++floor;
      EXPECT_TRUE(t.diagnosis.empty()) << strategy << ": " << t.diagnosis;
      EXPECT_LT(t.after.held_out.mean_m, 3 * 33e-6) << strategy;
    } else if (!t.converged) {
      EXPECT_NE(t.diagnosis.find("solver.max_iterations"), std::string::npos) << strategy << ": " << t.diagnosis;
      EXPECT_NE(t.diagnosis.find(other), std::string::npos) << strategy << ": " << t.diagnosis;
    } else {
      EXPECT_GT(t.variance_factor, 1e4) << strategy;
      EXPECT_NE(t.diagnosis.find("local minimum"), std::string::npos) << strategy << ": " << t.diagnosis;
      EXPECT_NE(t.diagnosis.find(other), std::string::npos) << strategy << ": " << t.diagnosis;
    }
  }
  // The guess is what makes these data easy: from the identity not both get there.
  EXPECT_LT(floor, 2);
}

// The same workflow from a URDF (examples/tracker/ur5_urdf.json): every
// joint origin free, the registration guessed, the calibrated URDF written.
// The true robot gives way to gravity (joint compliance), which no kinematic
// model holds: the held-out error stays well above what the covariance
// predicts from the noise (without compliance they agree: Urdf.* checks it).
TEST(TrackerExample, TheUrdfJobEndsInACalibratedUrdf) {
  const std::filesystem::path dir = test::ScratchDir("urdf");
  const nlohmann::json result = test::RunJobResult(Source("examples/tracker/ur5_urdf.json"), dir / "out");
  ASSERT_TRUE(result.contains("initial_guesses"));
  const nlohmann::json& t = result["trials"][result["best_trial"].get<int>()];
  EXPECT_NEAR(t["variance_factor"].get<double>(), 1.0, 0.25);
  const double held_out = t["after"]["held_out"]["rms_m"].get<double>();
  EXPECT_GT(t["before"]["held_out"]["rms_m"].get<double>(), 5e-3);  // millimetres after the registration guess
  const nlohmann::json ident = nlohmann::json::parse(test::ReadText(dir / "out/identifiability.json"));
  EXPECT_EQ(ident["rank"], 27);
  EXPECT_EQ(ident["num_parameters"], 51);  // 6 x 7 origin values, the tracker's 6, the reflector's 3
  const double predicted = ident["covariance"]["position_std_m"]["mean"].get<double>();
  EXPECT_LT(held_out, 1e-4);
  EXPECT_GT(held_out, 2 * predicted);
  const RobotModel urdf = LoadRobotModel(dir / "out/robot.urdf");
  EXPECT_EQ(urdf.joints.size(), 6u);
  EXPECT_NE(test::ReadText(dir / "out/robot.urdf").find("<robot name=\"ur5\">"), std::string::npos);
}

ceres::Solver::Summary FakeSummary(ceres::TerminationType type, const std::vector<double>& costs) {
  ceres::Solver::Summary s;
  s.termination_type = type;
  s.message = "fake";
  for (double c : costs) {
    ceres::IterationSummary it;
    it.cost = c;
    s.iterations.push_back(it);
  }
  return s;
}

TEST(DiagnoseTrial, NamesTheCauseAndWhatToChange) {
  SolverOptions o;
  o.max_iterations = 12;
  std::vector<double> falling, flat;
  for (int i = 0; i <= 12; ++i) {
    falling.push_back(100.0 / (1 + i));
    flat.push_back(50.0);
  }
  const std::string budget = DiagnoseTrial(o, FakeSummary(ceres::NO_CONVERGENCE, falling), true, 1.0);
  EXPECT_NE(budget.find("solver.max_iterations = 12"), std::string::npos) << budget;
  EXPECT_NE(budget.find("still falling"), std::string::npos) << budget;
  EXPECT_NE(budget.find("48"), std::string::npos) << budget;  // 4x the budget
  const std::string stuck = DiagnoseTrial(o, FakeSummary(ceres::NO_CONVERGENCE, flat), true, 1.0);
  EXPECT_NE(stuck.find("no longer falling"), std::string::npos) << stuck;
  const std::string failed = DiagnoseTrial(o, FakeSummary(ceres::FAILURE, {1.0}), true, 1.0);
  EXPECT_NE(failed.find("not finite"), std::string::npos) << failed;
  // Converged: quiet at the noise, loud far above it, quiet when the noise is not stated.
  EXPECT_EQ(DiagnoseTrial(o, FakeSummary(ceres::CONVERGENCE, {2.0, 1.0}), true, 1.2), "");
  EXPECT_NE(DiagnoseTrial(o, FakeSummary(ceres::CONVERGENCE, {2.0, 1.0}), true, 400).find("20.0x the stated noise"),
            std::string::npos);
  EXPECT_EQ(DiagnoseTrial(o, FakeSummary(ceres::CONVERGENCE, {2.0, 1.0}), false, 400), "");
  o.trust_region_strategy = TrustRegion::kDoglegTraditional;
  EXPECT_NE(DiagnoseTrial(o, FakeSummary(ceres::CONVERGENCE, {2.0, 1.0}), true, 400).find("\"levenberg_marquardt\""),
            std::string::npos);
}

}  // namespace
}  // namespace calib
