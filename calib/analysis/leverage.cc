#include "calib/analysis/leverage.h"

#include <Eigen/QR>
#include <Eigen/SVD>
#include <algorithm>

#include "models/base/eigen_decompositions.h"

namespace calib {

std::vector<double> SampleLeverage(const Eigen::MatrixXd& J,
                                   const std::vector<int>& sample_of_row,
                                   int num_samples,
                                   int rank) {
  std::vector<double> h(std::max(num_samples, 0), 0.0);
  const int n = static_cast<int>(J.cols());
  rank = std::min({rank, n, static_cast<int>(J.rows())});
  if (rank <= 0) return h;
  // U_r = J V_r S_r^-1, with V and S from the SVD of the small triangular
  // factor of J (the same as J's own).
  Eigen::MatrixXd R = J;
  if (J.rows() > n) {
    Eigen::HouseholderQR<Eigen::MatrixXd> qr(J);
    R = qr.matrixQR().topRows(n).triangularView<Eigen::Upper>();
  }
  const Eigen::BDCSVD<Eigen::MatrixXd> svd(R, Eigen::ComputeFullV);
  const Eigen::VectorXd s = svd.singularValues().head(rank);
  const Eigen::MatrixXd U = J * svd.matrixV().leftCols(rank) * s.cwiseInverse().asDiagonal();
  for (int r = 0; r < U.rows(); ++r) {
    const int i = sample_of_row[r];
    if (i >= 0 && i < num_samples) h[i] += U.row(r).squaredNorm();
  }
  return h;
}

std::vector<double> SampleLeverage(const Identifiability& id) {
  const Eigen::MatrixXd& Js = id.scaled_jacobian;
  Eigen::MatrixXd JB(Js.rows(), static_cast<Eigen::Index>(id.base.size()));
  for (size_t k = 0; k < id.base.size(); ++k) JB.col(static_cast<Eigen::Index>(k)) = Js.col(id.base[k]);
  return SampleLeverage(JB, id.sample_of_row, id.num_poses, static_cast<int>(id.base.size()));
}

}  // namespace calib
