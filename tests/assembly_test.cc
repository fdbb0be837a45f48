// The one assembly of a ceres::Problem (calib/engine/assembly.h), checked on
// a three-joint planar arm against what is written out by hand: a residual
// block per sample, dataset after dataset, over the value store's blocks;
// columns in the order the residuals use the blocks; fixed values held;
// the planes' own blocks; per-sample correction blocks; priors and bounds
// only with the constraints; and the residual vector of the assembled
// problem equal to the forward kinematics by hand. With 1 and 2 threads.
#include "calib/engine/assembly.h"

#include <ceres/ceres.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <utility>
#include <vector>

#include "tests/planar_arm.h"

namespace calib {
namespace {

using test::ArmProblem;
using test::ArmResidualsByHand;

// Threads: 1 (the builders' problem as it stands) and 2 (moved behind the
// parallel evaluation).
AssemblyOptions WithThreads(int threads, AssemblyOptions o = {}) {
  o.threads = threads;
  return o;
}

std::vector<double> Residuals(ceres::Problem& problem) {
  std::vector<double> r;
  EXPECT_TRUE(problem.Evaluate(ceres::Problem::EvaluateOptions(), nullptr, &r, nullptr, nullptr));
  return r;
}

Eigen::MatrixXd Dense(const ceres::CRSMatrix& m) {
  Eigen::MatrixXd d = Eigen::MatrixXd::Zero(m.num_rows, m.num_cols);
  for (int r = 0; r < m.num_rows; ++r) {
    for (int k = m.rows[r]; k < m.rows[r + 1]; ++k) d(r, m.cols[k]) = m.values[k];
  }
  return d;
}

void ExpectNear(const std::vector<double>& a, const std::vector<double>& b, double tolerance) {
  ASSERT_EQ(a.size(), b.size());
  for (size_t i = 0; i < a.size(); ++i) EXPECT_NEAR(a[i], b[i], tolerance * (1 + std::abs(b[i]))) << "row " << i;
}

TEST(Assembly, OneBlockPerSampleDatasetAfterDatasetOverTheValueStore) {
  for (int threads : {1, 2}) {
    CalibrationProblem p = ArmProblem();
    ParameterValues values = p.initial;
    const Assembly a = Assemble(p, p.parameters, &values, WithThreads(threads));
    ASSERT_EQ(a.measurements.size(), 9u) << "5 positions, 4 touches";
    EXPECT_EQ(a.problem->NumResidualBlocks(), 9) << "no priors";
    EXPECT_EQ(a.dataset_of, (std::vector<int>{0, 0, 0, 0, 0, 1, 1, 1, 1}));
    // Each residual reads the path's blocks (j1, j2, j3, tool translation and
    // rotation), a touch then its plane's normal and offset (table 7, 8; wall 9, 10).
    for (size_t i = 0; i < a.measurements.size(); ++i) {
      std::vector<double*> expected = {
          values[0].data(), values[1].data(), values[2].data(), values[3].data(), values[4].data()};
      if (i >= 5) {
        const int normal = 7 + 2 * test::ArmTouchPlanes()[i - 5];
        expected.push_back(values[normal].data());
        expected.push_back(values[normal + 1].data());
      }
      std::vector<double*> blocks;
      a.problem->GetParameterBlocksForResidualBlock(a.measurements[i], &blocks);
      EXPECT_EQ(blocks, expected) << "sample " << i << ", " << threads << " threads";
      EXPECT_EQ(a.problem->GetCostFunctionForResidualBlock(a.measurements[i])->num_residuals(), i < 5 ? 3 : 1);
      EXPECT_EQ(a.nuisance_of[i], nullptr);
      EXPECT_EQ(a.nuisance_size[i], 0);
    }
    EXPECT_TRUE(a.nuisance_values.empty());
    // The spare frame (5, 6) is read by nothing: not in the problem, not observed.
    ASSERT_EQ(a.observed.size(), 11u);
    for (int b = 0; b < 11; ++b) {
      const bool read = b != 5 && b != 6;
      EXPECT_EQ(a.problem->HasParameterBlock(values[b].data()), read) << b;
      EXPECT_EQ(a.observed[b], std::vector<bool>(p.layout[b].TangentSize(), read)) << b;
    }
    EXPECT_EQ(a.evaluation != nullptr, threads > 1);
  }
}

TEST(Assembly, ResidualsAreTheForwardKinematicsByHand) {
  for (int threads : {1, 2}) {
    CalibrationProblem p = ArmProblem();
    ParameterValues values = p.initial;
    Assembly a = Assemble(p, p.parameters, &values, WithThreads(threads));
    ExpectNear(Residuals(*a.problem), ArmResidualsByHand(values), 1e-12);
    // The problem reads the store: new values, new residuals.
    values[0][kDhA] += 0.01;
    values[2][kDhOffset] -= 0.05;
    values[3][1] += 0.004;
    values[10][0] += 0.002;  // the wall's offset
    ExpectNear(Residuals(*a.problem), ArmResidualsByHand(values), 1e-12);
  }
}

TEST(Assembly, ColumnsComeInTheOrderTheResidualsUseTheBlocks) {
  CalibrationProblem p = ArmProblem();
  test::Free(&p, {"j*.a", "j*.offset", "tool.tx", "table.d", "wall.d"});
  for (int threads : {1, 2}) {
    ParameterValues values = p.initial;
    Assembly a = Assemble(p, p.parameters, &values, WithThreads(threads));
    // In use order: the path's blocks, then the wall's (the first touch's)
    // before the table's, though the layout has the table first.
    ceres::Problem::EvaluateOptions in_use_order;
    for (int b : {0, 1, 2, 3, 4, 9, 10, 7, 8}) in_use_order.parameter_blocks.push_back(values[b].data());
    ceres::CRSMatrix by_default, expected;
    ASSERT_TRUE(a.problem->Evaluate(ceres::Problem::EvaluateOptions(), nullptr, nullptr, nullptr, &by_default));
    ASSERT_TRUE(a.problem->Evaluate(in_use_order, nullptr, nullptr, nullptr, &expected));
    EXPECT_EQ(by_default.num_cols, expected.num_cols);
    EXPECT_TRUE(Dense(by_default) == Dense(expected)) << threads << " threads";

    // And those columns are the derivatives by hand: central differences of
    // the residuals by hand in each free coordinate, in that order.
    const std::vector<std::pair<int, int>> free = {
        {0, kDhA}, {0, kDhOffset}, {1, kDhA}, {1, kDhOffset}, {2, kDhA}, {2, kDhOffset}, {3, 0}, {10, 0}, {8, 0}};
    const Eigen::MatrixXd J = Dense(by_default);
    ASSERT_EQ(J.rows(), 19);
    int column = 0;
    for (int c = 0; c < J.cols(); ++c) {
      if (J.col(c).isZero(0.0)) continue;  // a constant block's column, or the tool's rotation
      ASSERT_LT(column, static_cast<int>(free.size()));
      const auto [block, index] = free[column++];
      ParameterValues plus = p.initial, minus = p.initial;
      const double h = 1e-6;
      plus[block][index] += h;
      minus[block][index] -= h;
      const std::vector<double> rp = ArmResidualsByHand(plus), rm = ArmResidualsByHand(minus);
      for (int r = 0; r < J.rows(); ++r) {
        const double numeric = (rp[r] - rm[r]) / (2 * h);
        EXPECT_NEAR(J(r, c), numeric, 1e-5 * (1 + std::abs(numeric))) << "row " << r << ", column " << c;
      }
    }
    EXPECT_EQ(column, static_cast<int>(free.size()));
  }
}

TEST(Assembly, FixedValuesAreHeldAndFreeOnesMove) {
  CalibrationProblem p = ArmProblem();
  test::Free(&p, {"j1.a", "j2.offset", "tool.tx", "wall.d"});
  for (int threads : {1, 2}) {
    ParameterValues values = p.initial;
    Assembly a = Assemble(p, p.parameters, &values, WithThreads(threads));
    // Wholly fixed blocks are constant; partly free ones get a subset manifold.
    EXPECT_TRUE(a.problem->IsParameterBlockConstant(values[2].data()));
    EXPECT_TRUE(a.problem->IsParameterBlockConstant(values[4].data()));
    EXPECT_TRUE(a.problem->IsParameterBlockConstant(values[7].data()));
    EXPECT_FALSE(a.problem->IsParameterBlockConstant(values[0].data()));
    EXPECT_EQ(a.problem->ParameterBlockTangentSize(values[0].data()), 1);
    EXPECT_EQ(a.problem->ParameterBlockTangentSize(values[3].data()), 1);
    EXPECT_EQ(a.problem->ParameterBlockTangentSize(values[10].data()), 1);

    ceres::Solver::Options o;
    o.max_num_iterations = 50;
    ceres::Solver::Summary summary;
    ceres::Solve(o, a.problem.get(), &summary);
    ASSERT_TRUE(summary.IsSolutionUsable()) << summary.BriefReport();
    const std::vector<std::pair<int, int>> moved = {{0, kDhA}, {1, kDhOffset}, {3, 0}, {10, 0}};
    for (int b = 0; b < p.layout.size(); ++b) {
      for (size_t c = 0; c < values[b].size(); ++c) {
        const bool free = std::find(moved.begin(), moved.end(), std::make_pair(b, static_cast<int>(c))) != moved.end();
        if (free) {
          EXPECT_NE(values[b][c], p.initial[b][c]) << p.layout[b].name << "[" << c << "]";
        } else {
          EXPECT_EQ(values[b][c], p.initial[b][c]) << p.layout[b].name << "[" << c << "]";
        }
      }
    }
    // To the truth: the data were made without noise.
    const ParameterValues truth = test::ArmTruth(*p.model);
    EXPECT_NEAR(values[0][kDhA], truth[0][kDhA], 1e-8);
    EXPECT_NEAR(values[1][kDhOffset], truth[1][kDhOffset], 1e-8);
    EXPECT_NEAR(values[3][0], truth[3][0], 1e-8);
    EXPECT_NEAR(values[10][0], 0.602, 1e-8);
  }
}

TEST(Assembly, ThePlanesAreBlocksOfTheirOwn) {
  CalibrationProblem p = ArmProblem();
  ASSERT_EQ(p.layout.size(), 11);
  EXPECT_EQ(p.own_first, (std::vector<int>{7, 7}));
  EXPECT_EQ(p.layout[7].name, "table.normal");
  EXPECT_EQ(p.layout[10].name, "wall.offset");
  test::Free(&p, {"table"});
  ParameterValues values = p.initial;
  EXPECT_EQ(values[9], (std::vector<double>{1, 0, 0}));
  EXPECT_EQ(values[10], (std::vector<double>{0.6}));
  const Assembly a = Assemble(p, p.parameters, &values, WithThreads(1));
  // A free normal moves on its sphere (2 tangent coordinates); the wall stays.
  EXPECT_EQ(a.problem->ParameterBlockSize(values[7].data()), 3);
  EXPECT_EQ(a.problem->ParameterBlockTangentSize(values[7].data()), 2);
  EXPECT_NE(a.problem->GetManifold(values[7].data()), nullptr);
  EXPECT_FALSE(a.problem->IsParameterBlockConstant(values[8].data()));
  EXPECT_TRUE(a.problem->IsParameterBlockConstant(values[9].data()));
  EXPECT_TRUE(a.problem->IsParameterBlockConstant(values[10].data()));
}

TEST(Assembly, JointCorrectionsAddABlockPerSampleWithItsPrior) {
  const auto m = std::make_shared<RobotModel>(test::PlanarArm());
  const double sigma_q = 1e-3;
  std::vector<Dataset> datasets;
  datasets.push_back(InMemoryDataset("plain", MakePositionBuilder(*m, "tool", "root", test::ArmPositionSamples(*m))));
  datasets.push_back(InMemoryDataset("corrected",
                                     std::make_shared<PointPathBuilder>("position",
                                                                        PointKind{},
                                                                        FramePath(*m, "root", "tool"),
                                                                        test::ArmPositionSamples(*m),
                                                                        LossOptions(),
                                                                        sigma_q)));
  CalibrationProblem p = MakeProblem(m, std::move(datasets));
  test::Free(&p, {"j1.a"});
  for (int threads : {1, 2}) {
    ParameterValues values = p.initial;
    Assembly a = Assemble(p, p.parameters, &values, WithThreads(threads));
    ASSERT_EQ(a.measurements.size(), 10u);
    ASSERT_EQ(a.nuisance_values.size(), 5u) << "one block per corrected sample";
    for (int i = 0; i < 10; ++i) {
      std::vector<double*> blocks;
      a.problem->GetParameterBlocksForResidualBlock(a.measurements[i], &blocks);
      if (i < 5) {
        EXPECT_EQ(a.nuisance_of[i], nullptr);
        EXPECT_EQ(a.nuisance_size[i], 0);
        EXPECT_EQ(blocks.size(), 5u);
        continue;
      }
      // A block of the three path angles, zero at the start, the residual's last.
      EXPECT_EQ(a.nuisance_values[i - 5], std::vector<double>(3, 0.0));
      EXPECT_EQ(a.nuisance_of[i], a.nuisance_values[i - 5].data());
      EXPECT_EQ(a.nuisance_size[i], 3);
      ASSERT_EQ(blocks.size(), 6u);
      EXPECT_EQ(blocks.back(), a.nuisance_of[i]);
      EXPECT_FALSE(a.problem->IsParameterBlockConstant(blocks.back()));
    }
    // r = [W (p(q + delta) - m); delta / sigma_q] for a corrected sample.
    const std::vector<double> delta = {0.01, -0.02, 0.005};
    a.nuisance_values[2] = delta;
    const std::vector<double> r = Residuals(*a.problem);
    ASSERT_EQ(r.size(), 5u * 3 + 5u * 6);
    const int sample = 2, first = 15 + 6 * sample;
    const test::ArmPositionSample& n = test::ArmPositionNoise()[sample];
    std::vector<double> q = test::ArmPose(sample);
    for (int j = 0; j < 3; ++j) q[j] += delta[j];
    const Eigen::Vector3d e = test::ToolByHand(values, q) - test::ToolByHand(test::ArmTruth(*m), test::ArmPose(sample));
    for (int i = 0; i < 3; ++i) {
      EXPECT_NEAR(r[first + i], std::sqrt(n.weight) / n.sigma_m[i] * e[i], 1e-9);
      EXPECT_NEAR(r[first + 3 + i], delta[i] / sigma_q, 1e-12);
    }
    // The uncorrected twin of that sample sees the recorded angles.
    const Eigen::Vector3d e0 =
        test::ToolByHand(values, test::ArmPose(sample)) - test::ToolByHand(test::ArmTruth(*m), test::ArmPose(sample));
    for (int i = 0; i < 3; ++i) EXPECT_NEAR(r[3 * sample + i], std::sqrt(n.weight) / n.sigma_m[i] * e0[i], 1e-9);
  }
}

TEST(Assembly, PriorsAndBoundsOnlyWithTheConstraints) {
  CalibrationProblem p = ArmProblem();
  test::Free(&p, {"j1.a", "j2.offset"});
  p.parameters.prior[0][kDhA] = {true, 0.41, 0.005};
  p.parameters.lower[1][kDhOffset] = 0.05;
  p.parameters.upper[1][kDhOffset] = 0.2;
  for (int threads : {1, 2}) {
    ParameterValues values = p.initial;
    Assembly with = Assemble(p, p.parameters, &values, WithThreads(threads));
    EXPECT_EQ(with.measurements.size(), 9u);
    ASSERT_EQ(with.problem->NumResidualBlocks(), 10) << "the samples and one prior";
    // The prior's row comes last: (x - mean) / sigma = (0.4 - 0.41) / 0.005.
    const std::vector<double> r = Residuals(*with.problem);
    ASSERT_EQ(r.size(), 20u);
    EXPECT_NEAR(r.back(), -2.0, 1e-12);
    EXPECT_EQ(with.problem->GetParameterLowerBound(values[1].data(), kDhOffset), 0.05);
    EXPECT_EQ(with.problem->GetParameterUpperBound(values[1].data(), kDhOffset), 0.2);

    ParameterValues alone_values = p.initial;
    Assembly alone = Assemble(p, p.parameters, &alone_values, WithThreads(threads, AssemblyOptions::DataAlone()));
    EXPECT_EQ(alone.problem->NumResidualBlocks(), 9);
    EXPECT_EQ(alone.problem->GetParameterLowerBound(alone_values[1].data(), kDhOffset),
              -std::numeric_limits<double>::max());
    ExpectNear(Residuals(*alone.problem), ArmResidualsByHand(alone_values), 1e-12);
  }
}

TEST(Assembly, TheEliminationProjectorRemovesTheNuisanceColumns) {
  // N spans two directions of R^4; P has orthonormal rows orthogonal to them,
  // so |P r|^2 is the least-squares remainder min_delta |r + N delta|^2.
  Eigen::MatrixXd N(4, 2);
  N << 1, 0, 1, 1, 0, 2, 1, -1;
  const Eigen::MatrixXd P = EliminationProjector(N);
  ASSERT_EQ(P.rows(), 2);
  ASSERT_EQ(P.cols(), 4);
  EXPECT_LT((P * P.transpose() - Eigen::MatrixXd::Identity(2, 2)).norm(), 1e-14);
  EXPECT_LT((P * N).norm(), 1e-14);
  const Eigen::Vector4d r(0.3, -1.0, 2.0, 0.5);
  const Eigen::VectorXd delta = N.colPivHouseholderQr().solve(-r);
  EXPECT_NEAR((P * r).squaredNorm(), (r + N * delta).squaredNorm(), 1e-14);
}

}  // namespace
}  // namespace calib
