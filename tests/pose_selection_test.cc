// Pose selection: the incremental (determinant lemma / Woodbury) greedy choice
// equals a brute-force greedy choice, exchange ends at a local optimum, and
// the selected subset beats random subsets on the index it maximises.
#include "calib/analysis/pose_selection.h"

#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <numeric>
#include <random>

#include "calib/engine/job.h"
#include "tests/test_util.h"

namespace calib {
namespace {

std::vector<Eigen::MatrixXd> RandomBlocks(int count, int n, uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> g(0.0, 1.0);
  std::vector<Eigen::MatrixXd> blocks;
  for (int k = 0; k < count; ++k) {
    Eigen::MatrixXd G(3, n);
    for (int i = 0; i < 3; ++i) {
      for (int j = 0; j < n; ++j) G(i, j) = g(rng) * (1.0 + j);  // uneven columns
    }
    blocks.push_back(G);
  }
  return blocks;
}

double LogDetOf(const std::vector<Eigen::MatrixXd>& blocks, const std::vector<int>& chosen, double eps) {
  const int n = static_cast<int>(blocks[0].cols());
  Eigen::MatrixXd M = eps * Eigen::MatrixXd::Identity(n, n);
  for (int k : chosen) M += blocks[k].transpose() * blocks[k];
  return 2.0 * Eigen::LLT<Eigen::MatrixXd>(M).matrixL().toDenseMatrix().diagonal().array().log().sum();
}

TEST(PoseSelection, IncrementalGreedyEqualsBruteForce) {
  const auto blocks = RandomBlocks(40, 6, 3);
  PoseSelectionOptions o;
  o.count = 8;
  o.max_exchange_passes = 0;
  const PoseSelection sel = SelectPoses(blocks, o);
  // Brute force: at each step add the pose with the largest log det (same eps).
  Eigen::MatrixXd all = Eigen::MatrixXd::Zero(6, 6);
  for (const auto& G : blocks) all += G.transpose() * G;
  const double eps = 1e-9 * all.trace() / 6;
  std::vector<int> chosen;
  for (int step = 0; step < o.count; ++step) {
    int best = -1;
    double best_value = -1e300;
    for (int k = 0; k < 40; ++k) {
      if (std::find(chosen.begin(), chosen.end(), k) != chosen.end()) continue;
      std::vector<int> trial = chosen;
      trial.push_back(k);
      const double v = LogDetOf(blocks, trial, eps);
      if (v > best_value) {
        best_value = v;
        best = k;
      }
    }
    chosen.push_back(best);
  }
  std::sort(chosen.begin(), chosen.end());
  EXPECT_EQ(sel.indices, chosen);
}

TEST(PoseSelection, ExchangeEndsAtALocalOptimum) {
  const auto blocks = RandomBlocks(30, 5, 4);
  PoseSelectionOptions o;
  o.count = 6;
  const PoseSelection sel = SelectPoses(blocks, o);
  EXPECT_GE(sel.index_after, sel.index_greedy);
  const double best = LogDetOf(blocks, sel.indices, 0);
  for (size_t slot = 0; slot < sel.indices.size(); ++slot) {
    for (int k = 0; k < 30; ++k) {
      if (std::find(sel.indices.begin(), sel.indices.end(), k) != sel.indices.end()) continue;
      std::vector<int> swapped = sel.indices;
      swapped[slot] = k;
      EXPECT_LE(LogDetOf(blocks, swapped, 0), best + 1e-9);
    }
  }
}

TEST(PoseSelection, EveryCriterionBeatsRandomSubsetsOnTheSeedProblem) {
  const CalibrationProblem job = LoadJob(test::Source("examples/seed1/exp1.json"), SilentReporter());
  int n = 0;
  const auto blocks = SampleBlocks(job, &n);
  EXPECT_EQ(n, 47);
  EXPECT_EQ(blocks.size(), 300u);
  for (const char* criterion : {"O1", "O3", "O4"}) {
    PoseSelectionOptions o;
    o.count = 40;
    o.criterion = *PoseCriterionNames().Find(criterion);
    o.max_exchange_passes = 2;
    const PoseSelection sel = SelectPoses(blocks, o);
    EXPECT_EQ(sel.indices.size(), 40u);
    EXPECT_GT(sel.index_after, sel.index_random) << criterion;
    EXPECT_GE(sel.index_after, sel.index_greedy) << criterion;
    // The index recomputed from the chosen blocks is the one reported.
    Eigen::MatrixXd M = Eigen::MatrixXd::Zero(n, n);
    for (int k : sel.indices) M += blocks[k].transpose() * blocks[k];
    EXPECT_NEAR(PoseIndex(M, o.criterion, 40), sel.index_after, 1e-9 * sel.index_after) << criterion;  // summation order
  }
}

TEST(PoseSelection, BadCountsAndCriteriaAreRejected) {
  std::string error;
  PoseSelectionOptions o;
  EXPECT_FALSE(PoseCriterionNames().Find("O2").has_value());
  o.criterion = PoseCriterion::kAccuracy;  // calib plan's, not an index select-poses computes
  EXPECT_FALSE(o.IsValid(100, &error));
  o.criterion = PoseCriterion::kO1;
  o.count = 100;
  EXPECT_FALSE(o.IsValid(100, &error));
  EXPECT_NE(error.find("--count"), std::string::npos);
}

}  // namespace
}  // namespace calib
