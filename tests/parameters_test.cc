// Parameter selection, the seed's perturbation (eq. 4), fixed values held by
// SubsetManifold, bounds and priors.
#include "calib/engine/parameters.h"

#include <ceres/ceres.h>
#include <gtest/gtest.h>

#include "datasets/io/robot_io.h"
#include "problems/losses.h"
#include "problems/rotation_manifold.h"
#include "tests/test_util.h"

namespace calib {
namespace {

RobotModel Icub() { return LoadRobotModel(test::Source("models/robots/icub_v1.json")); }

TEST(Parameters, GlobPatternsMatchNames) {
  const RobotModel m = Icub();
  const ParameterLayout layout(m);
  EXPECT_EQ(MatchParameters(layout, "r_elbow").size(), 4u);
  EXPECT_EQ(MatchParameters(layout, "r_elbow.a").size(), 1u);
  EXPECT_EQ(MatchParameters(layout, "*.offset").size(), m.joints.size());
  EXPECT_EQ(MatchParameters(layout, "l_shoulder_*.d").size(), 3u);
  EXPECT_TRUE(MatchParameters(layout, "r_elbow.b").empty());
  EXPECT_EQ(m.CoordinateName(m.JointBlock(m.JointIndex("r_elbow")), kDhAlpha), "r_elbow.alpha");
  // Frames: translation tx, ty, tz and rotation rx, ry, rz.
  EXPECT_EQ(MatchParameters(layout, "r_index_tip").size(), 6u);
  EXPECT_EQ(MatchParameters(layout, "r_index_tip.r*").size(), 3u);
  EXPECT_EQ(MatchParameters(layout, "r_index_tip.tz")[0].name, "r_index_tip.tz");
}

TEST(Parameters, PerturbationFollowsSeedEquation4) {
  const RobotModel nominal = Icub();
  const ParameterLayout layout(nominal);
  ParameterValues values = nominal.Values();
  ParameterSet set(layout);
  for (const Coordinate& c : MatchParameters(layout, "r_*")) set.free[c.block][c.index] = true;
  PerCoordinate<bool> used;
  for (int b = 0; b < layout.size(); ++b) used.emplace_back(layout[b].TangentSize(), true);
  std::mt19937_64 rng(1);
  PerturbFree(layout, set, used, 0.3, &rng, &values);
  int moved = 0;
  for (size_t j = 0; j < nominal.joints.size(); ++j) {
    for (int c = 0; c < kDhSize; ++c) {
      const double x0 = nominal.joints[j].p[c], x = values[j][c];
      if (!set.free[j][c] || x0 == 0.0) {
        EXPECT_EQ(x, x0) << nominal.CoordinateName(j, c);  // fixed or zero: untouched
        continue;
      }
      EXPECT_LE(std::abs(x - x0), 0.3 * std::abs(x0) + 1e-15);
      moved += x != x0;
    }
  }
  EXPECT_GT(moved, 15);
}

// r = x - target on a 4-block, to check which coordinates a solve may move.
struct ToTarget {
  template <typename T>
  bool operator()(const T* x, T* r) const {
    for (int i = 0; i < 4; ++i) r[i] = x[i] - T(1.0 + i);
    return true;
  }
};

// Solves the ToTarget problem on r_elbow's block under `set`.
std::vector<double> SolveToTarget(const RobotModel& m, const ParameterSet& set) {
  const int j = m.JointIndex("r_elbow");
  ParameterValues values = m.Values();
  values[j] = {0.0, 0.0, 0.25, 0.0};
  ceres::Problem problem;
  problem.AddResidualBlock(new ceres::AutoDiffCostFunction<ToTarget, 4, 4>(new ToTarget), nullptr, values[j].data());
  set.Apply(ParameterLayout(m), &values, &problem);
  ceres::Solver::Options options;
  options.logging_type = ceres::SILENT;
  options.function_tolerance = options.gradient_tolerance = options.parameter_tolerance = 1e-15;
  ceres::Solver::Summary summary;
  ceres::Solve(options, &problem, &summary);
  EXPECT_EQ(summary.termination_type, ceres::CONVERGENCE) << summary.message;
  return values[j];
}

TEST(Parameters, FixedValuesAndPriorsAreApplied) {
  const RobotModel m = Icub();
  ParameterSet set{ParameterLayout(m)};
  const int j = m.JointIndex("r_elbow");
  set.free[j] = {true, true, false, true};     // alpha fixed
  set.prior[j][kDhOffset] = {true, 0.0, 1.0};  // offset pulled to 0 with sigma 1
  const auto x = SolveToTarget(m, set);
  // LM on a linear problem converges geometrically: allow 1e-6.
  EXPECT_NEAR(x[kDhA], 1.0, 1e-6);  // free: at the target
  EXPECT_NEAR(x[kDhD], 2.0, 1e-6);
  EXPECT_EQ(x[kDhAlpha], 0.25);          // fixed: untouched
  EXPECT_NEAR(x[kDhOffset], 2.0, 1e-6);  // target 4, prior 0, equal weights
}

TEST(Parameters, BoundsAreApplied) {
  const RobotModel m = Icub();
  ParameterSet set{ParameterLayout(m)};
  const int j = m.JointIndex("r_elbow");
  set.free[j][kDhA] = true;
  set.upper[j][kDhA] = 0.5;  // below the target 1
  const auto x = SolveToTarget(m, set);
  EXPECT_NEAR(x[kDhA], 0.5, 1e-6);
  EXPECT_EQ(x[kDhD], 0.0);  // fixed
}

TEST(RotationManifold, IsConsistentAndMatchesNumericDifferences) {
  // Plus/Minus round trip, and the Plus Jacobian against central differences,
  // for the full manifold and a yaw-only one.
  const double x[4] = {0.1, -0.2, 0.3, std::sqrt(1 - 0.01 - 0.04 - 0.09)};
  for (const std::vector<int>& fixed : {std::vector<int>{}, std::vector<int>{0, 1}}) {
    const RotationManifold m(fixed);
    const int n = m.TangentSize();
    const double delta[3] = {0.03, -0.02, 0.05};
    double y[4], back[3];
    ASSERT_TRUE(m.Plus(x, delta, y));
    ASSERT_TRUE(m.Minus(y, x, back));
    for (int i = 0; i < n; ++i) EXPECT_NEAR(back[i], delta[i], 1e-12);
    double J[12];
    m.PlusJacobian(x, J);
    const double h = 1e-6;
    for (int i = 0; i < n; ++i) {
      double dp[3] = {0, 0, 0}, dm[3] = {0, 0, 0}, yp[4], ym[4];
      dp[i] = h;
      dm[i] = -h;
      m.Plus(x, dp, yp);
      m.Plus(x, dm, ym);
      for (int r = 0; r < 4; ++r) EXPECT_NEAR(J[r * n + i], (yp[r] - ym[r]) / (2 * h), 1e-8);
    }
    double Jm[12];
    m.MinusJacobian(x, Jm);
    for (int i = 0; i < n; ++i) {
      for (int k = 0; k < n; ++k) {
        double dot = 0;
        for (int r = 0; r < 4; ++r) dot += Jm[i * 4 + r] * J[r * n + k];
        EXPECT_NEAR(dot, i == k ? 1.0 : 0.0, 1e-12);  // MinusJacobian * PlusJacobian = I
      }
    }
  }
}

TEST(Losses, SumOfNormsIsTheEuclideanNorm) {
  SumOfNormsLoss loss(1e-6);
  for (double norm : {0.0, 1e-3, 0.5, 3.0}) {
    double rho[3];
    loss.Evaluate(norm * norm, rho);
    EXPECT_NEAR(0.5 * rho[0], norm, 1e-6);  // Ceres cost 1/2 rho(|r|^2) ~ |r|
    EXPECT_TRUE(std::isfinite(rho[1]));
    // rho' by central differences
    const double s = norm * norm + 1e-3, h = 1e-7;
    double lo[3], hi[3], mid[3];
    loss.Evaluate(s - h, lo);
    loss.Evaluate(s + h, hi);
    loss.Evaluate(s, mid);
    EXPECT_NEAR(mid[1], (hi[0] - lo[0]) / (2 * h), 1e-5 * std::abs(mid[1]));
    EXPECT_NEAR(mid[2], (hi[1] - lo[1]) / (2 * h), 1e-4 * std::abs(mid[2]));
  }
  std::string error;
  // A loss is one of the named types (the job reader refuses others, naming them) with a positive scale.
  EXPECT_FALSE(LossTypeNames().Find("tukey").has_value());
  EXPECT_EQ(LossTypeNames().Find("cauchy"), LossType::kCauchy);
  const LossOptions cauchy{LossType::kCauchy, 1.0}, flat{LossType::kCauchy, 0.0};
  EXPECT_TRUE(cauchy.IsValid(&error));
  EXPECT_FALSE(flat.IsValid(&error));
}

}  // namespace
}  // namespace calib
