// calib plan on the URDF tracker example (examples/tracker/plan_urdf.json):
// the accuracy the covariance predicts for each number of chosen poses
// against an independent Monte Carlo study on a simulated true robot (fresh
// noise, one calibration per draw, the error at the test configurations
// against the truth), the selection against random choices, and the files.
#include "calib/analysis/plan.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>

#include "calib/report/plan_report.h"
#include "datasets/io/csv.h"
#include "models/base/reporter.h"
#include "tests/test_util.h"

namespace calib {
namespace {

using test::Source;

struct Planned {
  CalibrationProblem problem;
  PlanOptions options;
  std::vector<std::vector<double>> candidates;
  Plan plan;
};

const Planned& Example() {
  static const Planned p = [] {
    Planned out;
    out.problem = LoadPlan(Source("examples/tracker/plan_urdf.json"), SilentReporter(), &out.options, &out.candidates);
    out.plan = MakePlan(out.problem, out.options, out.candidates, SilentReporter());
    return out;
  }();
  return p;
}

TEST(Plan, PredictionAgreesWithMonteCarloWithinTwentyPercent) {
  const Plan& plan = Example().plan;
  ASSERT_EQ(plan.rows.size(), 7u);
  EXPECT_EQ(plan.free_parameters, 51);
  EXPECT_EQ(plan.base_parameters, 27);
  for (const PlanRow& r : plan.rows) {
    SCOPED_TRACE(r.poses);
    ASSERT_TRUE(r.identifiable);
    ASSERT_TRUE(std::isfinite(r.monte_carlo_rms_m)) << r.monte_carlo_message;
    EXPECT_GE(r.monte_carlo_converged, 45);
    EXPECT_NEAR(r.monte_carlo_rms_m / r.predicted_rms_m, 1.0, 0.2);
    EXPECT_GE(r.predicted_max_m, r.predicted_rms_m);
  }
}

TEST(Plan, MorePosesPredictLessErrorAndChosenPosesBeatRandomOnes) {
  const Plan& plan = Example().plan;
  for (size_t k = 1; k < plan.rows.size(); ++k) {
    EXPECT_LT(plan.rows[k].predicted_rms_m, plan.rows[k - 1].predicted_rms_m) << plan.rows[k].poses;
  }
  EXPECT_LT(plan.predicted_all_rms_m, plan.rows.back().predicted_rms_m);
  for (const PlanRow& r : plan.rows) {
    SCOPED_TRACE(r.poses);
    EXPECT_GT(r.index, r.index_random);  // what the selection maximises
    EXPECT_LT(r.predicted_rms_m, r.random_predicted_rms_m);
    EXPECT_EQ(static_cast<int>(r.indices.size()), r.poses);
  }
  // Where it matters most, with few poses: a clear margin.
  EXPECT_LT(plan.rows[0].predicted_rms_m, 0.8 * plan.rows[0].random_predicted_rms_m);
}

TEST(Plan, TooFewPosesAreNotIdentifiable) {
  const Planned& e = Example();
  PlanOptions o = e.options;
  o.pose_counts = {5, 9};  // 15 and 27 residuals for 27 identifiable values
  o.draws = 10;
  o.random_subsets = 3;
  const Plan plan = MakePlan(e.problem, o, e.candidates, SilentReporter());
  ASSERT_EQ(plan.rows.size(), 2u);
  EXPECT_FALSE(plan.rows[0].identifiable);
  EXPECT_TRUE(std::isnan(plan.rows[0].predicted_rms_m));
  EXPECT_FALSE(plan.rows[0].monte_carlo_message.empty());
  EXPECT_EQ(plan.rows[0].random_identifiable, 0);
}

TEST(Plan, WritesPosesWithinTheLimitsAndTheTable) {
  const Plan& plan = Example().plan;
  const std::filesystem::path dir = test::ScratchDir("plan_outputs");
  WritePlanOutputs(plan, "plan_urdf.json", dir, true);
  for (const char* f : {"plan.json", "plan.csv", "plan.md", "plan.html", "plan.svg"}) {
    EXPECT_TRUE(std::filesystem::exists(dir / f)) << f;
  }
  const RobotModel& model = *Example().problem.model;
  for (const PlanRow& r : plan.rows) {
    char name[64];
    std::snprintf(name, sizeof name, "poses/poses_%03d.csv", r.poses);
    const CsvTable t = ReadCsv(dir / name);
    ASSERT_EQ(static_cast<int>(t.rows.size()), r.poses);
    for (size_t k = 0; k < t.rows.size(); ++k) {
      for (const Variable& v : model.variables) {
        const double q = std::stod(t.rows[k][t.Column(v.name)]);
        EXPECT_NEAR(q, plan.candidate_configurations[r.indices[k]][&v - model.variables.data()], 1e-11);
        EXPECT_GE(q, v.lower);
        EXPECT_LE(q, v.upper);
      }
    }
  }
  const CsvTable table = ReadCsv(dir / "plan.csv");
  ASSERT_EQ(table.rows.size(), plan.rows.size());
  EXPECT_NEAR(std::stod(table.rows[2][table.Column("predicted_rms_m")]), plan.rows[2].predicted_rms_m, 1e-12);
}

TEST(Plan, TargetAccuracyNamesTheFewestPoses) {
  Plan plan = Example().plan;
  plan.options.target_rms_m = 0.5 * (plan.rows[2].predicted_rms_m + plan.rows[3].predicted_rms_m);
  EXPECT_EQ(RecommendedPoses(plan), plan.rows[3].poses);
  plan.options.target_rms_m = 1e-9;
  EXPECT_EQ(RecommendedPoses(plan), 0);
}

TEST(Plan, AStandardDhModelIsPredictedWithinTwentyPercentToo) {
  PlanOptions o;
  std::vector<std::vector<double>> candidates;
  const CalibrationProblem p = LoadPlan(Source("examples/tracker/plan_dh.json"), SilentReporter(), &o, &candidates);
  const Plan plan = MakePlan(p, o, candidates, SilentReporter());
  EXPECT_EQ(plan.base_parameters, 25);
  ASSERT_EQ(plan.rows.size(), 3u);
  for (const PlanRow& r : plan.rows) {
    SCOPED_TRACE(r.poses);
    ASSERT_TRUE(std::isfinite(r.monte_carlo_rms_m)) << r.monte_carlo_message;
    EXPECT_NEAR(r.monte_carlo_rms_m / r.predicted_rms_m, 1.0, 0.2);
  }
}

// "accuracy": the O1 choice exchanged on the predicted accuracy itself. Its
// objective, kept by Woodbury updates, is the predicted rms that the
// covariance gives by another road (SVD of the subset's Jacobian,
// propagation by name); it never does worse than O1 and its Monte Carlo agrees.
TEST(Plan, TheAccuracyCriterionLowersThePredictionItOptimises) {
  const Planned& e = Example();
  PlanOptions o = e.options;
  o.criterion = PoseCriterion::kAccuracy;
  o.pose_counts = {12, 30};
  o.draws = 30;
  const Plan plan = MakePlan(e.problem, o, e.candidates, SilentReporter());
  ASSERT_EQ(plan.rows.size(), 2u);
  for (const PlanRow& r : plan.rows) {
    SCOPED_TRACE(r.poses);
    const PlanRow* o1 = nullptr;
    for (const PlanRow& x : e.plan.rows) o1 = x.poses == r.poses ? &x : o1;
    ASSERT_NE(o1, nullptr);
    EXPECT_NEAR(r.index / r.predicted_rms_m, 1.0, 1e-9);
    EXPECT_LE(r.predicted_rms_m, o1->predicted_rms_m * (1 + 1e-12));
    EXPECT_LT(r.predicted_rms_m, r.random_predicted_rms_m);
    ASSERT_TRUE(std::isfinite(r.monte_carlo_rms_m)) << r.monte_carlo_message;
    EXPECT_NEAR(r.monte_carlo_rms_m / r.predicted_rms_m, 1.0, 0.2);
  }
}

TEST(Plan, TheSamePlanFileGivesTheSameBytes) {
  std::string first;
  for (int k = 0; k < 2; ++k) {
    PlanOptions o;
    std::vector<std::vector<double>> candidates;
    const CalibrationProblem p = LoadPlan(Source("examples/tracker/plan_urdf.json"), SilentReporter(), &o, &candidates);
    o.pose_counts = {15, 30};
    o.draws = 10;
    const std::string bytes = PlanJson(MakePlan(p, o, candidates, SilentReporter()), "plan").dump(1);
    if (k == 0) first = bytes;
    EXPECT_EQ(bytes, first);
  }
}

}  // namespace
}  // namespace calib
