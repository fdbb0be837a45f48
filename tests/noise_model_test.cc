// NoiseModel: each way of stating noise against its covariance written out by
// hand, the square root and its inverse against that covariance and the
// Mahalanobis distance, the one number for reports, and what "unstated" means.
#include "problems/noise_model.h"

#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <Eigen/LU>
#include <cmath>

namespace calib {
namespace {

// Sigma = L L^T is what a square root has to satisfy; a weight w divides it.
void ExpectSquareRootOf(const NoiseModel& n, const Eigen::MatrixXd& covariance) {
  for (double w : {1.0, 4.0, 0.25, 7.0}) {
    const Eigen::MatrixXd L = n.SqrtCovariance(w);
    const Eigen::MatrixXd expected = covariance / w;
    EXPECT_LT((L * L.transpose() - expected).norm(), 1e-14 * expected.norm()) << "w = " << w;
    EXPECT_TRUE(L.isLowerTriangular(0.0)) << L;
    const Eigen::MatrixXd I = Eigen::MatrixXd::Identity(n.dim(), n.dim());
    EXPECT_LT((n.SqrtInformation(w) * L - I).norm(), 1e-12) << "w = " << w;
    EXPECT_LT((L * n.SqrtInformation(w) - I).norm(), 1e-12) << "w = " << w;
  }
}

TEST(NoiseModel, IsotropicIsSigmaSquaredTimesTheIdentity) {
  const NoiseModel n = NoiseModel::Isotropic(0.002);
  EXPECT_TRUE(n.stated());
  EXPECT_EQ(n.dim(), 3);
  EXPECT_LT((n.Covariance() - 4e-6 * Eigen::Matrix3d::Identity()).norm(), 1e-20);
  ExpectSquareRootOf(n, 4e-6 * Eigen::MatrixXd::Identity(3, 3));
  // sqrt(w) / sigma on the diagonal: w = 4 whitens a 1 mm error of a 2 mm sigma to 1.
  EXPECT_LT((n.SqrtInformation(4.0) - 1000.0 * Eigen::MatrixXd::Identity(3, 3)).norm(), 1e-9);
  EXPECT_EQ(n.EquivalentSigma(), 0.002);  // exactly: no round trip through a square root

  const NoiseModel one = NoiseModel::Isotropic(5e-4, 1);
  EXPECT_EQ(one.dim(), 1);
  EXPECT_DOUBLE_EQ(one.Covariance()(0, 0), 2.5e-7);
  EXPECT_EQ(one.EquivalentSigma(), 5e-4);
}

TEST(NoiseModel, PerAxisIsADiagonalCovariance) {
  const NoiseModel n = NoiseModel::PerAxis(Eigen::Vector3d(1e-3, 2e-3, 4e-3));
  EXPECT_TRUE(n.stated());
  EXPECT_EQ(n.dim(), 3);
  const Eigen::MatrixXd expected = Eigen::Vector3d(1e-6, 4e-6, 16e-6).asDiagonal();
  EXPECT_LT((n.Covariance() - expected).norm(), 1e-20);
  ExpectSquareRootOf(n, expected);
  // sqrt((1 + 4 + 16) e-6 / 3) = sqrt(7e-6).
  EXPECT_NEAR(n.EquivalentSigma(), std::sqrt(7e-6), 1e-17);
  // Equal sigmas per axis are isotropic, and answer exactly.
  EXPECT_EQ(NoiseModel::PerAxis(Eigen::Vector2d(3e-4, 3e-4)).EquivalentSigma(), 3e-4);
  EXPECT_EQ(NoiseModel::PerAxis(Eigen::Vector2d(3e-4, 3e-4)).dim(), 2);
}

TEST(NoiseModel, FromCovarianceHasTheCholeskyFactorWrittenOutByHand) {
  // [[4, 2], [2, 3]] = L L^T with L = [[2, 0], [1, sqrt(2)]].
  Eigen::Matrix2d c;
  c << 4, 2, 2, 3;
  const NoiseModel n = NoiseModel::FromCovariance(c);
  EXPECT_TRUE(n.stated());
  EXPECT_EQ(n.dim(), 2);
  Eigen::Matrix2d L;
  L << 2, 0, 1, std::sqrt(2.0);
  EXPECT_LT((n.SqrtCovariance() - L).norm(), 1e-15);
  EXPECT_LT((n.SqrtCovariance(4.0) - L / 2).norm(), 1e-15);
  // L^-1 = [[1/2, 0], [-1/(2 sqrt 2), 1/sqrt 2]].
  Eigen::Matrix2d W;
  W << 0.5, 0, -1 / (2 * std::sqrt(2.0)), 1 / std::sqrt(2.0);
  EXPECT_LT((n.SqrtInformation() - W).norm(), 1e-15);
  // Anisotropic: sqrt(trace / dim) = sqrt(7 / 2).
  EXPECT_NEAR(n.EquivalentSigma(), std::sqrt(3.5), 1e-15);
}

TEST(NoiseModel, FromCovarianceOfAStereoPointAndOfAFourVector) {
  // A point whose depth is noisier and correlated with x (3x3, the fixed-size
  // path), and a 4x4 (the dynamic path).
  Eigen::Matrix3d c3;
  c3 << 1e-6, 0, 5e-7, 0, 1e-6, 0, 5e-7, 0, 9e-6;
  const NoiseModel n3 = NoiseModel::FromCovariance(c3);
  EXPECT_EQ(n3.dim(), 3);
  ExpectSquareRootOf(n3, c3);
  EXPECT_LT((n3.Covariance() - c3).norm(), 1e-20);
  EXPECT_NEAR(n3.EquivalentSigma(), std::sqrt(11e-6 / 3), 1e-17);

  Eigen::MatrixXd A(4, 4);
  A << 1, 2, 0, 1, 0, 1, 3, 0, 2, 0, 1, 1, 1, 1, 0, 2;
  const Eigen::MatrixXd c4 = A * A.transpose() + Eigen::MatrixXd::Identity(4, 4);
  const NoiseModel n4 = NoiseModel::FromCovariance(c4);
  EXPECT_EQ(n4.dim(), 4);
  ExpectSquareRootOf(n4, c4);
  EXPECT_NEAR(n4.EquivalentSigma(), std::sqrt(c4.trace() / 4), 1e-14);
}

TEST(NoiseModel, TheWhitenedResidualIsTheMahalanobisDistance) {
  // |W e|^2 = w e^T Sigma^-1 e, Sigma^-1 applied by a solve rather than through W.
  Eigen::Matrix3d c;
  c << 4e-6, 1e-6, 0, 1e-6, 2e-6, -5e-7, 0, -5e-7, 9e-6;
  const Eigen::Vector3d e(1e-3, -2e-3, 5e-4);
  for (const NoiseModel& n : {NoiseModel::FromCovariance(c),
                              NoiseModel::PerAxis(Eigen::Vector3d(1e-3, 2e-3, 3e-3)),
                              NoiseModel::Isotropic(2e-3)}) {
    const Eigen::MatrixXd sigma = n.Covariance();
    for (double w : {1.0, 2.5}) {
      const double expected = w * e.dot(sigma.ldlt().solve(e));
      EXPECT_NEAR((n.SqrtInformation(w) * e).squaredNorm(), expected, 1e-12 * expected);
    }
  }
}

TEST(NoiseModel, UnstatedWhitensByOneAndSaysSo) {
  for (int dim : {1, 3}) {
    const NoiseModel n = NoiseModel::Unstated(dim);
    EXPECT_FALSE(n.stated());
    EXPECT_EQ(n.dim(), dim);
    EXPECT_TRUE(n.SqrtCovariance().isIdentity(0.0));
    EXPECT_TRUE(n.SqrtInformation().isIdentity(0.0));
    EXPECT_EQ(n.EquivalentSigma(), 1.0);  // residuals stay in metres
    // A weight still scales the information.
    EXPECT_LT((n.SqrtInformation(9.0) - 3.0 * Eigen::MatrixXd::Identity(dim, dim)).norm(), 1e-15);
  }
  const NoiseModel by_default;
  EXPECT_FALSE(by_default.stated());
  EXPECT_EQ(by_default.dim(), 3);
  // A stated sigma of 1 is still stated.
  EXPECT_TRUE(NoiseModel::Isotropic(1.0).stated());
}

}  // namespace
}  // namespace calib
