// The dense decompositions of Eigen::MatrixXd the engine uses, instantiated
// once (eigen_decompositions.cc) rather than in every file that uses them:
// each one costs tens of seconds of compiling in every such file, which made
// up a large part of the first build of `calib`. Include this header instead
// of (or besides) <Eigen/SVD>, <Eigen/QR> and <Eigen/Eigenvalues> wherever one
// of these types is used; the code compiled is the same.
#pragma once

#include <Eigen/Core>
#include <Eigen/Eigenvalues>
#include <Eigen/QR>
#include <Eigen/SVD>

extern template class Eigen::BDCSVD<Eigen::MatrixXd>;
extern template class Eigen::JacobiSVD<Eigen::MatrixXd>;
extern template class Eigen::HouseholderQR<Eigen::MatrixXd>;
extern template class Eigen::ColPivHouseholderQR<Eigen::MatrixXd>;
extern template class Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd>;
