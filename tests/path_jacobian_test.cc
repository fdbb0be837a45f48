// The chain-rule residuals (PointCost, PlaneCost) against autodiff of the
// whole chain and against numeric differences, on paths with reversed links,
// frames at both ends and inverse frame steps, at zero and random angles and
// at perturbed parameter values.
#include <ceres/gradient_checker.h>
#include <gtest/gtest.h>

#include <memory>
#include <random>

#include "datasets/io/robot_io.h"
#include "problems/point/point_kind.h"
#include "tests/path_costs.h"
#include "problems/skin_touch/skin_touch_builder.h"
#include "tests/test_util.h"

namespace calib {
namespace {

using test::Source;

struct Case {
  std::string robot, name;
  std::shared_ptr<const KinematicPath> path;
  RobotModel model;
};

// A robot with a joint of every convention and type, in two branches, so that
// paths run some of them reversed.
RobotModel MixedConventions() {
  const nlohmann::json robot = nlohmann::json::parse(R"({
    "name": "mixed",
    "joints": [
      {"name": "j1", "a": 0.05, "d": 0.3, "alpha": 1.2, "offset": 0.1, "limits": [-3, 3]},
      {"name": "j2", "convention": "mdh", "a": 0.2, "d": 0.04, "alpha": -0.7, "offset": 0.2, "limits": [-3, 3]},
      {"name": "j3", "convention": "hayati", "a": 0.3, "d": 0.01, "alpha": 0.3, "offset": -0.1, "beta": 0.05,
       "limits": [-3, 3]},
      {"name": "j4", "convention": "origin", "xyz": [0.1, -0.05, 0.2], "rpy": [0.3, -0.2, 0.5],
       "axis": [0.2, 0.3, 0.9], "offset": 0.05, "limits": [-3, 3]},
      {"name": "j5", "convention": "origin", "type": "prismatic", "xyz": [0.02, 0.03, 0.1], "rpy": [-0.4, 0.1, 0.2],
       "axis": [1, 0, 0.2], "offset": 0.01, "limits": [-0.2, 0.2]},
      {"name": "j6", "convention": "origin", "type": "fixed", "xyz": [0.01, 0.02, 0.07], "rpy": [0.1, 0.2, -0.3]},
      {"name": "j7", "convention": "origin", "xyz": [0, 0.1, 0], "rpy": [0, 0, 0.4], "axis": [0, 1, 0],
       "limits": [-2, 2]},
      {"name": "k2", "convention": "mdh", "a": 0.1, "d": -0.03, "alpha": 0.9, "offset": -0.2, "limits": [-3, 3]},
      {"name": "k3", "convention": "hayati", "a": 0.2, "d": 0.02, "alpha": -0.2, "offset": 0.1, "beta": -0.04,
       "limits": [-3, 3]},
      {"name": "k4", "type": "prismatic", "a": 0.1, "d": 0.2, "alpha": 0.4, "offset": 0.3, "limits": [-0.1, 0.3]},
      {"name": "k5", "convention": "origin", "xyz": [0.03, 0.01, 0.1], "rpy": [0.2, 0.1, -0.1],
       "axis": [0.1, 0.9, 0.3], "offset": -0.02, "limits": [-3, 3]}
    ],
    "chains": [{"name": "arm", "joints": ["j1", "j2", "j3", "j4", "j5", "j6", "j7"]},
               {"name": "side", "joints": ["j1", "k2", "k3", "k4", "k5"]}],
    "frames": [{"name": "tip", "parent": "j7", "transform": {"xyz": [0.01, 0, 0.05], "rpy": [0.1, 0, 0]}},
               {"name": "side", "parent": "k5", "transform": {"xyz": [0, 0.02, 0.03], "rpy": [0, 0.2, 0]}}]
  })");
  return RobotModelFromJson(robot, "mixed.json");
}

std::vector<Case> Paths() {
  std::vector<Case> cases;
  RobotModel icub = LoadRobotModel(Source("models/robots/icub_v1.json"));
  cases.push_back({"icub_v1",
                   "self-touch chain (reversed arm, fingertip frame)",
                   SkinTouchPath(icub, "l_wrist_prosup", "r_index_tip"),
                   icub});
  RobotModel arms = LoadRobotModel(Source("models/robots/arms_robot.json"));
  cases.push_back({"arms_robot",
                   "camera -> hand (inverse camera frame, reversed neck, arm, hand frame)",
                   FramePath(arms, "camera", "hand"),
                   arms});
  RobotModel ur5 = LoadRobotModel(Source("models/robots/ur5_probe.json"));
  cases.push_back(
      {"ur5_probe", "world -> probe (inverse world frame, arm, probe frame)", FramePath(ur5, "world", "probe"), ur5});
  RobotModel urdf = LoadRobotModel(Source("models/robots/ur5.urdf"));
  cases.push_back(
      {"ur5.urdf", "root -> tool0 (URDF origins, two fixed frames)", FramePath(urdf, "root", "tool0"), urdf});
  RobotModel mixed = MixedConventions();
  cases.push_back({"mixed", "root -> tip (every convention and joint type)", FramePath(mixed, "root", "tip"), mixed});
  cases.push_back({"mixed",
                   "side -> tip (the other branch reversed: origin, prismatic DH, Hayati, modified DH)",
                   FramePath(mixed, "side", "tip"),
                   mixed});
  return cases;
}

// Joint angles for `c`'s robot, each uniform in [-1.5, 1.5] rad.
std::vector<double> RandomAngles(const Case& c, std::mt19937_64* rng) {
  std::uniform_real_distribution<double> angle(-1.5, 1.5);
  std::vector<double> q(c.model.variables.size());
  for (double& x : q) x = angle(*rng);
  return q;
}

// Block values of the path, moved off the CAD values (exact zeros and right
// angles hide errors), quaternions kept unit.
std::vector<std::vector<double>> PerturbedValues(const Case& c, std::mt19937_64* rng) {
  std::uniform_real_distribution<double> u(-0.05, 0.05);
  std::vector<std::vector<double>> values = c.path->BlockValues(c.model);
  for (size_t k = 0; k < values.size(); ++k) {
    for (double& x : values[k]) x += u(*rng);
    if (values[k].size() == 4 && c.model.Block(c.path->blocks()[k]).kind == ParameterBlock::kRotation) {
      Eigen::Map<Eigen::Vector4d>(values[k].data()).normalize();
    }
  }
  return values;
}

// Max |J_a - J_b| over every block, and the scale of J_a.
void Compare(ceres::CostFunction& a,
             ceres::CostFunction& b,
             const std::vector<std::vector<double>>& values,
             double* worst,
             double* scale,
             double* residual_gap) {
  const int m = a.num_residuals();
  std::vector<const double*> params;
  for (const auto& v : values) params.push_back(v.data());
  std::vector<std::vector<double>> ja(values.size()), jb(values.size());
  std::vector<double*> pa, pb;
  for (size_t k = 0; k < values.size(); ++k) {
    ja[k].assign(m * a.parameter_block_sizes()[k], 0.0);
    jb[k].assign(m * a.parameter_block_sizes()[k], 0.0);
    pa.push_back(ja[k].data());
    pb.push_back(jb[k].data());
  }
  std::vector<double> ra(m), rb(m);
  ASSERT_TRUE(a.Evaluate(params.data(), ra.data(), pa.data()));
  ASSERT_TRUE(b.Evaluate(params.data(), rb.data(), pb.data()));
  *worst = *scale = *residual_gap = 0;
  for (int i = 0; i < m; ++i) *residual_gap = std::max(*residual_gap, std::abs(ra[i] - rb[i]));
  for (size_t k = 0; k < values.size(); ++k) {
    for (size_t i = 0; i < ja[k].size(); ++i) {
      *scale = std::max(*scale, std::abs(ja[k][i]));
      *worst = std::max(*worst, std::abs(ja[k][i] - jb[k][i]));
    }
  }
}

TEST(PathJacobian, PointCostEqualsAutodiffOfTheWholeChain) {
  std::mt19937_64 rng(7);
  for (const Case& c : Paths()) {
    for (int trial = 0; trial < 20; ++trial) {
      const std::vector<double> q =
          trial == 0 ? std::vector<double>(c.model.variables.size(), 0.0) : RandomAngles(c, &rng);
      const std::vector<std::vector<double>> values =
          trial == 0 ? c.path->BlockValues(c.model) : PerturbedValues(c, &rng);
      Eigen::Matrix3d W;
      W << 900, 10, -5, 0, 800, 20, 0, 0, 1000;  // a full square-root information
      const Eigen::Vector3d target(0.1, -0.2, 0.05);
      const auto fast = test::PointCost(c.path, q, target, W);
      const auto reference = test::PointCost(c.path, q, target, W, Derivatives::kChainAutodiff);
      double worst, scale, gap;
      Compare(*fast, *reference, values, &worst, &scale, &gap);
      EXPECT_GT(scale, 1.0) << c.name;
      EXPECT_LT(worst, 1e-12 * scale) << c.name << ", trial " << trial;
      EXPECT_LT(gap, 1e-10) << c.name << ", trial " << trial;
    }
  }
}

TEST(PathJacobian, PointCostMatchesNumericDifferences) {
  std::mt19937_64 rng(8);
  for (const Case& c : Paths()) {
    const std::vector<double> q = RandomAngles(c, &rng);
    const std::vector<std::vector<double>> values = PerturbedValues(c, &rng);
    const auto cost = test::PointCost(c.path, q, Eigen::Vector3d::Zero(), Eigen::Matrix3d::Identity() * 1000);
    std::vector<const double*> params;
    for (const auto& v : values) params.push_back(v.data());
    double scale = 0, worst = 0;
    const ceres::GradientChecker::ProbeResults results = test::ProbeAgainstNumeric(*cost, params, &scale, &worst);
    EXPECT_LT(worst, 1e-6 * scale) << c.name << ": " << results.error_log;
  }
}

TEST(PathJacobian, CorrectedPointCostMatchesNumericDifferencesAndThePlainCost) {
  // Errors in variables: the angle-correction block's derivative (from the
  // offsets' columns) against numeric differences, on every path kind; and
  // the residual at a correction delta is the plain residual at q + delta
  // with the prior rows delta / sigma below it.
  std::mt19937_64 rng(10);
  std::uniform_real_distribution<double> small(-0.01, 0.01);
  for (const Case& c : Paths()) {
    const std::vector<double> q = RandomAngles(c, &rng);
    std::vector<std::vector<double>> values = PerturbedValues(c, &rng);
    const std::vector<int>& vars = c.path->Variables();
    std::vector<double> delta(vars.size());
    for (double& d : delta) d = small(rng);
    values.push_back(delta);
    Eigen::Matrix3d W;
    W << 900, 10, -5, 0, 800, 20, 0, 0, 1000;
    const double sigma = 0.002;
    const Eigen::Vector3d target(0.1, -0.2, 0.05);
    const auto corrected = test::PointCost(c.path, q, target, W, Derivatives::kChainRule, sigma);
    ceres::CostFunction& cost = *corrected;
    ASSERT_EQ(cost.num_residuals(), 3 + static_cast<int>(vars.size()));
    std::vector<const double*> params;
    for (const auto& v : values) params.push_back(v.data());
    double scale = 0, worst = 0;
    const ceres::GradientChecker::ProbeResults results = test::ProbeAgainstNumeric(cost, params, &scale, &worst);
    EXPECT_GT(results.jacobians.back().cwiseAbs().maxCoeff(), 1.0) << c.name;
    EXPECT_LT(worst, 1e-6 * scale) << c.name << ": " << results.error_log;

    std::vector<double> moved = q;
    for (size_t j = 0; j < vars.size(); ++j) moved[vars[j]] += delta[j];
    const auto plain = test::PointCost(c.path, moved, target, W);
    std::vector<double> r(cost.num_residuals()), r_plain(3);
    ASSERT_TRUE(cost.Evaluate(params.data(), r.data(), nullptr));
    ASSERT_TRUE(plain->Evaluate(params.data(), r_plain.data(), nullptr));
    for (int i = 0; i < 3; ++i) EXPECT_NEAR(r[i], r_plain[i], 1e-9) << c.name;
    for (size_t j = 0; j < vars.size(); ++j) EXPECT_NEAR(r[3 + j], delta[j] / sigma, 1e-12) << c.name;
  }
}

TEST(PathJacobian, PlaneCostEqualsAutodiffOfTheWholeChain) {
  std::mt19937_64 rng(9);
  for (const Case& c : Paths()) {
    for (int trial = 0; trial < 10; ++trial) {
      const std::vector<double> q = RandomAngles(c, &rng);
      std::vector<std::vector<double>> values = PerturbedValues(c, &rng);
      values.push_back({0.48, -0.6, 0.64});  // unit normal
      values.push_back({0.07});
      const auto fast = test::PlaneCost(c.path, q, 0.002, 2e4);
      const auto reference = test::PlaneCost(c.path, q, 0.002, 2e4, Derivatives::kChainAutodiff);
      double worst, scale, gap;
      Compare(*fast, *reference, values, &worst, &scale, &gap);
      EXPECT_GT(scale, 1.0) << c.name;
      EXPECT_LT(worst, 1e-12 * scale) << c.name << ", trial " << trial;
      EXPECT_LT(gap, 1e-9) << c.name;
    }
  }
}

// The residual values against each kind's equation written out here, with
// the end point from the path's own forward kinematics (KinematicPath::
// Evaluate): the costs above are held to each other, this holds them to the
// equations (point, plane, held contact).
TEST(PathJacobian, ResidualValuesAreTheKindsEquations) {
  std::mt19937_64 rng(12);
  Eigen::Matrix3d W;
  W << 900, 10, -5, 0, 800, 20, 0, 0, 1000;
  const Eigen::Vector3d target(0.1, -0.2, 0.05), n(0.48, -0.6, 0.64), contact(0.02, -0.05, 0.1);
  const double d = 0.07, s = 0.002, w = 2e4;
  for (const Case& c : Paths()) {
    const std::vector<double> q = RandomAngles(c, &rng);
    std::vector<std::vector<double>> values = PerturbedValues(c, &rng);
    std::vector<const double*> path_values;
    for (const auto& v : values) path_values.push_back(v.data());
    const Eigen::Vector3d p = c.path->Evaluate<double>(path_values.data(), q.data()).topRightCorner<3, 1>();
    for (Derivatives derivatives : {Derivatives::kChainRule, Derivatives::kChainAutodiff, Derivatives::kNumeric}) {
      Eigen::Vector3d r;
      ASSERT_TRUE(test::PointCost(c.path, q, target, W, derivatives)->Evaluate(path_values.data(), r.data(), nullptr));
      EXPECT_LT((r - W * (p - target)).norm(), 1e-9) << c.name;
      std::vector<const double*> plane = path_values;
      const double offset[1] = {d};
      plane.push_back(n.data());
      plane.push_back(offset);
      double rp = 0;
      ASSERT_TRUE(test::PlaneCost(c.path, q, s, w, derivatives)->Evaluate(plane.data(), &rp, nullptr));
      EXPECT_NEAR(rp, w * (n.dot(p) - d - s), 1e-9) << c.name;
      std::vector<const double*> held = path_values;
      held.push_back(contact.data());
      const Eigen::Vector3d o(1e-3, -2e-3, 5e-4);
      ASSERT_TRUE(test::ContactCost(c.path, q, o, W, derivatives)->Evaluate(held.data(), r.data(), nullptr));
      EXPECT_LT((r - W * (p - contact - o)).norm(), 1e-9) << c.name;
    }
  }
}

TEST(PathJacobian, BlocksNotAskedForAreLeftAlone) {
  // Ceres passes null for constant blocks; the others must still be right.
  const Case c = Paths()[0];
  std::vector<double> q(c.model.variables.size(), 0.3);
  const std::vector<std::vector<double>> values = c.path->BlockValues(c.model);
  const auto fast = test::PointCost(c.path, q, Eigen::Vector3d::Zero(), Eigen::Matrix3d::Identity());
  const auto reference =
      test::PointCost(c.path, q, Eigen::Vector3d::Zero(), Eigen::Matrix3d::Identity(), Derivatives::kChainAutodiff);
  std::vector<const double*> params;
  for (const auto& v : values) params.push_back(v.data());
  std::vector<std::vector<double>> ja(values.size()), jb(values.size());
  std::vector<double*> pa, pb;
  for (size_t k = 0; k < values.size(); ++k) {
    ja[k].assign(3 * values[k].size(), -7.0);
    jb[k].assign(3 * values[k].size(), 0.0);
    pa.push_back(k % 2 ? nullptr : ja[k].data());
    pb.push_back(jb[k].data());
  }
  double ra[3], rb[3];
  ASSERT_TRUE(fast->Evaluate(params.data(), ra, pa.data()));
  ASSERT_TRUE(reference->Evaluate(params.data(), rb, pb.data()));
  for (size_t k = 0; k < values.size(); k += 2) {
    for (size_t i = 0; i < ja[k].size(); ++i) EXPECT_NEAR(ja[k][i], jb[k][i], 1e-12);
  }
  for (size_t k = 1; k < values.size(); k += 2) EXPECT_EQ(ja[k][0], -7.0);  // untouched
}

}  // namespace
}  // namespace calib
