// The parallel evaluation (calib/engine/parallel_evaluation.h): a problem
// whose residual blocks answer from a cache filled on 1, 2, 3 or more
// threads gives the cost, residuals, gradient and Jacobian of plain
// ceres::Problem::Evaluate bit for bit, the cache really answers (each block
// evaluated once per point), it never answers a request it was not filled
// for, and a solve lands on the same bits whatever the thread count.
#include "calib/engine/parallel_evaluation.h"

#include <ceres/ceres.h>
#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <memory>
#include <utility>
#include <vector>

#include "calib/engine/assembly.h"
#include "tests/planar_arm.h"

namespace calib {
namespace {

// Delegates to `inner` and counts the calls.
class CountingCost : public ceres::CostFunction {
 public:
  CountingCost(const ceres::CostFunction* inner, std::atomic<int>* calls) : inner_(inner), calls_(calls) {
    set_num_residuals(inner->num_residuals());
    *mutable_parameter_block_sizes() = inner->parameter_block_sizes();
  }
  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override {
    ++*calls_;
    return inner_->Evaluate(parameters, residuals, jacobians);
  }

 private:
  const ceres::CostFunction* inner_;
  std::atomic<int>* calls_;
};

// The residual blocks of `plain` again, behind a cache filled on `threads`
// threads: same blocks, losses, manifolds and constant blocks (all still
// owned by `plain`), each cost function counted.
struct Cached {
  std::vector<std::unique_ptr<CountingCost>> counted;
  std::atomic<int> calls{0};
  std::unique_ptr<ParallelEvaluation> evaluation;
  std::unique_ptr<ceres::Problem> problem;

  Cached(const ceres::Problem& plain, int threads) : evaluation(std::make_unique<ParallelEvaluation>(threads)) {
    ceres::Problem::Options o;
    o.evaluation_callback = evaluation.get();
    o.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
    o.manifold_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
    problem = std::make_unique<ceres::Problem>(o);
    std::vector<ceres::ResidualBlockId> ids;
    plain.GetResidualBlocks(&ids);
    for (ceres::ResidualBlockId id : ids) {
      std::vector<double*> blocks;
      plain.GetParameterBlocksForResidualBlock(id, &blocks);
      for (double* b : blocks) {
        if (problem->HasParameterBlock(b)) continue;
        problem->AddParameterBlock(b, plain.ParameterBlockSize(b), const_cast<ceres::Manifold*>(plain.GetManifold(b)));
        if (plain.IsParameterBlockConstant(b)) problem->SetParameterBlockConstant(b);
      }
      counted.push_back(std::make_unique<CountingCost>(plain.GetCostFunctionForResidualBlock(id), &calls));
      auto* cost = new CachedCost(counted.back().get(), blocks);
      evaluation->Add(cost);
      problem->AddResidualBlock(
          cost, const_cast<ceres::LossFunction*>(plain.GetLossFunctionForResidualBlock(id)), blocks);
    }
    evaluation->MatchConstantBlocks(*problem);
  }
};

struct Evaluation {
  double cost = 0;
  std::vector<double> residuals, gradient;
  ceres::CRSMatrix jacobian;
};

Evaluation EvaluateAll(ceres::Problem& problem) {
  Evaluation e;
  EXPECT_TRUE(problem.Evaluate(ceres::Problem::EvaluateOptions(), &e.cost, &e.residuals, &e.gradient, &e.jacobian));
  return e;
}

void ExpectBitwiseEqual(const Evaluation& a, const Evaluation& b, int threads) {
  EXPECT_EQ(a.cost, b.cost) << threads << " threads";
  EXPECT_EQ(a.residuals, b.residuals) << threads << " threads";
  EXPECT_EQ(a.gradient, b.gradient) << threads << " threads";
  EXPECT_EQ(a.jacobian.num_rows, b.jacobian.num_rows);
  EXPECT_EQ(a.jacobian.num_cols, b.jacobian.num_cols);
  EXPECT_EQ(a.jacobian.rows, b.jacobian.rows) << threads << " threads";
  EXPECT_EQ(a.jacobian.cols, b.jacobian.cols) << threads << " threads";
  EXPECT_EQ(a.jacobian.values, b.jacobian.values) << threads << " threads";
}

// The arm problem with some values free, a prior, a robust loss on the
// touches, and its values moved off the start (a point where every block
// has a residual and a gradient).
CalibrationProblem ArmProblemToEvaluate() {
  CalibrationProblem p = test::ArmProblem({LossType::kCauchy, 2.0});
  test::Free(&p, {"j*.a", "j2.offset", "tool.tx", "table", "wall.d"});
  p.parameters.prior[0][kDhA] = {true, 0.41, 0.005};
  return p;
}

ParameterValues Moved(ParameterValues v) {
  v[0][kDhA] += 0.003;
  v[1][kDhOffset] -= 0.02;
  v[8][0] += 0.001;
  return v;
}

TEST(ParallelEvaluation, EqualsPlainEvaluationBitForBit) {
  const CalibrationProblem p = ArmProblemToEvaluate();
  ParameterValues values = Moved(p.initial);
  Assembly plain = Assemble(p, p.parameters, &values, AssemblyOptions{true, {}, 1});
  ASSERT_EQ(plain.evaluation, nullptr);
  const Evaluation expected = EvaluateAll(*plain.problem);
  ASSERT_EQ(expected.residuals.size(), 20u);
  ASSERT_GT(expected.jacobian.num_cols, 0);
  for (int threads : {1, 2, 3, 16}) {
    Cached cached(*plain.problem, threads);
    ExpectBitwiseEqual(EvaluateAll(*cached.problem), expected, threads);
    // Each block was evaluated once, by the cache: Ceres' own requests were
    // all answered from it.
    EXPECT_EQ(cached.calls.load(), plain.problem->NumResidualBlocks()) << threads << " threads";
    // A residual-only evaluation fills the cache without Jacobians and again answers from it.
    cached.calls = 0;
    std::vector<double> residuals;
    double cost = 0;
    ASSERT_TRUE(cached.problem->Evaluate(ceres::Problem::EvaluateOptions(), &cost, &residuals, nullptr, nullptr));
    EXPECT_EQ(residuals, expected.residuals);
    EXPECT_EQ(cost, expected.cost);
    EXPECT_EQ(cached.calls.load(), plain.problem->NumResidualBlocks());
  }
}

TEST(ParallelEvaluation, TheAssemblyWithThreadsEvaluatesAsWithout) {
  const CalibrationProblem p = ArmProblemToEvaluate();
  ParameterValues one_values = Moved(p.initial);
  Assembly one = Assemble(p, p.parameters, &one_values, AssemblyOptions{true, {}, 1});
  const Evaluation expected = EvaluateAll(*one.problem);
  for (int threads : {2, 3}) {
    ParameterValues values = Moved(p.initial);
    Assembly a = Assemble(p, p.parameters, &values, AssemblyOptions{true, {}, threads});
    ASSERT_NE(a.evaluation, nullptr);
    ExpectBitwiseEqual(EvaluateAll(*a.problem), expected, threads);
  }
}

TEST(ParallelEvaluation, ASolveLandsOnTheSameBitsWhateverTheThreadCount) {
  const CalibrationProblem p = ArmProblemToEvaluate();
  auto solve = [&](int threads) {
    ParameterValues values = Moved(p.initial);
    Assembly a = Assemble(p, p.parameters, &values, AssemblyOptions{true, {}, threads});
    ceres::Solver::Options o;
    o.max_num_iterations = 100;
    o.function_tolerance = o.parameter_tolerance = 1e-14;
    ceres::Solver::Summary s;
    ceres::Solve(o, a.problem.get(), &s);
    EXPECT_TRUE(s.IsSolutionUsable()) << s.BriefReport();
    EXPECT_GT(s.iterations.size(), 2u);
    return std::make_pair(values, s.final_cost);
  };
  const auto [expected, expected_cost] = solve(1);
  for (int threads : {2, 4}) {
    const auto [values, cost] = solve(threads);
    EXPECT_EQ(values, expected) << threads << " threads";
    EXPECT_EQ(cost, expected_cost) << threads << " threads";
  }
}

// r = [x0 y - 1, sin(x1) + y], blocks x (2) and y (1); fails when y < 0.
class SmallCost : public ceres::SizedCostFunction<2, 2, 1> {
 public:
  bool Evaluate(double const* const* p, double* r, double** J) const override {
    const double *x = p[0], *y = p[1];
    if (y[0] < 0) return false;
    r[0] = x[0] * y[0] - 1;
    r[1] = std::sin(x[1]) + y[0];
    if (J && J[0]) {
      J[0][0] = y[0], J[0][1] = 0, J[0][2] = 0, J[0][3] = std::cos(x[1]);
    }
    if (J && J[1]) J[1][0] = x[0], J[1][1] = 1;
    return true;
  }
};

TEST(ParallelEvaluation, TheCacheAnswersOnlyTheRequestItWasFilledFor) {
  SmallCost small;
  std::atomic<int> calls{0};
  CountingCost inner(&small, &calls);
  std::vector<double> x = {2.0, 0.5}, y = {0.25};
  CachedCost cost(&inner, {x.data(), y.data()});
  double const* at[] = {x.data(), y.data()};
  double r[2], jx[4], jy[2];
  double* both[] = {jx, jy};
  double* only_x[] = {jx, nullptr};

  cost.Refresh(false);
  EXPECT_EQ(calls, 1);
  ASSERT_TRUE(cost.Evaluate(at, r, nullptr));
  EXPECT_EQ(calls, 1) << "from the cache";
  EXPECT_EQ(r[0], 2.0 * 0.25 - 1);
  EXPECT_EQ(r[1], std::sin(0.5) + 0.25);
  ASSERT_TRUE(cost.Evaluate(at, r, both));  // Jacobians the cache does not hold
  EXPECT_EQ(calls, 2);
  EXPECT_EQ(jx[3], std::cos(0.5));

  // Jacobians of x alone (y held constant): only that request is answered.
  cost.SetJacobiansWanted({true, false});
  cost.Refresh(true);
  EXPECT_EQ(calls, 3);
  jx[0] = jx[3] = 0;
  ASSERT_TRUE(cost.Evaluate(at, r, only_x));
  EXPECT_EQ(calls, 3) << "from the cache";
  EXPECT_EQ(jx[0], 0.25);
  EXPECT_EQ(jx[3], std::cos(0.5));
  ASSERT_TRUE(cost.Evaluate(at, r, both));
  EXPECT_EQ(calls, 4);
  EXPECT_EQ(jy[0], 2.0);
  ASSERT_TRUE(cost.Evaluate(at, r, nullptr));  // residuals alone: not from a Jacobian evaluation
  EXPECT_EQ(calls, 5);

  // Another point (the same memory, other values, as in a line search) is computed.
  const std::vector<double> x2 = {3.0, 0.5};
  double const* elsewhere[] = {x2.data(), y.data()};
  ASSERT_TRUE(cost.Evaluate(elsewhere, r, only_x));
  EXPECT_EQ(calls, 6);
  EXPECT_EQ(r[0], 3.0 * 0.25 - 1);
  x[0] = 3.0;
  ASSERT_TRUE(cost.Evaluate(at, r, only_x));
  EXPECT_EQ(calls, 7) << "the cache holds the values it was filled at, not the pointers";

  // A failed evaluation is answered as a failure.
  y[0] = -1;
  cost.Refresh(false);
  EXPECT_FALSE(cost.Evaluate(at, r, nullptr));
  EXPECT_EQ(calls, 8);
}

}  // namespace
}  // namespace calib
