// Each sample's leverage (calib/analysis/leverage.h): the hat matrix's
// diagonal blocks on a small linear case, the pseudo-inverse's below full
// rank, and on a run: they sum to its rank, and removing the sample of the
// highest leverage loses more information than removing that of the lowest.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <numeric>
#include <random>

#include "calib/analysis/findings.h"
#include "calib/analysis/leverage.h"
#include "calib/engine/job.h"
#include "tests/test_util.h"

namespace calib {
namespace {

Eigen::MatrixXd Random(int rows, int cols, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> unit(0.0, 1.0);
  Eigen::MatrixXd J(rows, cols);
  for (int r = 0; r < rows; ++r) {
    for (int c = 0; c < cols; ++c) J(r, c) = unit(rng);
  }
  return J;
}

// Two rows per sample; the traces of H's diagonal blocks.
std::vector<double> BlockTraces(const Eigen::MatrixXd& H) {
  std::vector<double> t(H.rows() / 2, 0.0);
  for (int r = 0; r < H.rows(); ++r) t[r / 2] += H(r, r);
  return t;
}

std::vector<int> TwoRowsEach(int rows) {
  std::vector<int> s(rows);
  for (int r = 0; r < rows; ++r) s[r] = r / 2;
  return s;
}

TEST(Leverage, IsTheHatMatrixDiagonalOfALinearFit) {
  Eigen::MatrixXd J = Random(20, 4, 3);
  J.row(7) *= 30;  // one sample far out: its leverage near its rows
  const Eigen::MatrixXd H = J * (J.transpose() * J).inverse() * J.transpose();
  const std::vector<double> expected = BlockTraces(H);
  const std::vector<double> h = SampleLeverage(J, TwoRowsEach(20), 10, 4);
  ASSERT_EQ(h.size(), 10u);
  for (size_t i = 0; i < h.size(); ++i) EXPECT_NEAR(h[i], expected[i], 1e-12) << i;
  EXPECT_NEAR(std::accumulate(h.begin(), h.end(), 0.0), 4.0, 1e-12);
  EXPECT_EQ(std::max_element(h.begin(), h.end()) - h.begin(), 3);  // the sample of row 7
  EXPECT_GT(h[3], 0.9);
  // Column scales do not change it.
  const Eigen::MatrixXd scaled = J * Eigen::Vector4d(1e-3, 1, 50, 2).asDiagonal();
  const std::vector<double> hs = SampleLeverage(scaled, TwoRowsEach(20), 10, 4);
  for (size_t i = 0; i < h.size(); ++i) EXPECT_NEAR(hs[i], h[i], 1e-9) << i;
}

TEST(Leverage, BelowFullRankIsThatOfThePseudoInverse) {
  Eigen::MatrixXd J = Random(16, 4, 5);
  J.col(3) = 2 * J.col(0) - J.col(1);  // rank 3
  const Eigen::MatrixXd pinv = J.completeOrthogonalDecomposition().pseudoInverse();
  const std::vector<double> expected = BlockTraces(J * pinv);
  const std::vector<double> h = SampleLeverage(J, TwoRowsEach(16), 8, 3);
  for (size_t i = 0; i < h.size(); ++i) EXPECT_NEAR(h[i], expected[i], 1e-9) << i;
  EXPECT_NEAR(std::accumulate(h.begin(), h.end(), 0.0), 3.0, 1e-9);
}

// log det(J^T J) of the rows of J without those of `sample`.
double LogDetWithout(const Eigen::MatrixXd& J, const std::vector<int>& sample_of_row, int sample) {
  std::vector<int> keep;
  for (int r = 0; r < J.rows(); ++r) {
    if (sample_of_row[r] != sample) keep.push_back(r);
  }
  Eigen::MatrixXd K(keep.size(), J.cols());
  for (size_t i = 0; i < keep.size(); ++i) K.row(static_cast<Eigen::Index>(i)) = J.row(keep[i]);
  return std::log((K.transpose() * K).determinant());
}

TEST(Leverage, OnARunSumsToTheRankAndMarksThePosesThatCarryTheInformation) {
  const CalibrationProblem job = LoadJob(test::Source("examples/tracker/ur5_urdf.json"), SilentReporter());
  const AnalyzedRun run = RunAndAnalyze(job, SilentReporter(), false);
  ASSERT_GE(run.run.best, 0);
  const RunFindings f = ComputeFindings(job, run);
  const Identifiability& id = run.at_solution.identifiability;
  ASSERT_EQ(f.leverage.size(), f.residuals.size());
  EXPECT_NEAR(std::accumulate(f.leverage.begin(), f.leverage.end(), 0.0), id.rank, 1e-6);
  for (size_t i = 0; i < f.leverage.size(); ++i) {
    EXPECT_GE(f.leverage[i], -1e-12) << i;
    EXPECT_LE(f.leverage[i], f.residuals[i].dimension + 1e-12) << i;
  }
  // Brute force: the information (log det J_B^T J_B over the base columns)
  // without the highest-leverage sample falls more than without the lowest.
  Eigen::MatrixXd JB(id.scaled_jacobian.rows(), static_cast<Eigen::Index>(id.base.size()));
  for (size_t k = 0; k < id.base.size(); ++k) JB.col(static_cast<Eigen::Index>(k)) = id.scaled_jacobian.col(id.base[k]);
  const double all = std::log((JB.transpose() * JB).determinant());
  const int high = static_cast<int>(std::max_element(f.leverage.begin(), f.leverage.end()) - f.leverage.begin());
  const int low = static_cast<int>(std::min_element(f.leverage.begin(), f.leverage.end()) - f.leverage.begin());
  ASSERT_NE(high, low);
  const double loss_high = all - LogDetWithout(JB, id.sample_of_row, high);
  const double loss_low = all - LogDetWithout(JB, id.sample_of_row, low);
  EXPECT_GT(loss_low, 0);
  EXPECT_GT(loss_high, 1.5 * loss_low) << "h " << f.leverage[high] << " vs " << f.leverage[low];
  // Every sample was located (a point kind): its place is the reflector's in the root frame.
  for (const SamplePlace& p : f.places) EXPECT_TRUE(p.located);
}

}  // namespace
}  // namespace calib
