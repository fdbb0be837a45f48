#include "problems/point/point_kind.h"

#include <Eigen/Geometry>
#include <cmath>

#include "models/base/quantity.h"
#include "problems/path_jacobian.h"

namespace calib {

template class SampleBuilder<PointKind>;

void AddEncoderNoise(const KinematicPath& path,
                     const std::vector<const double*>& values,
                     double sigma_rad,
                     std::vector<PointSample>* samples) {
  const int k = static_cast<int>(path.Variables().size());
  Eigen::Matrix<double, 3, Eigen::Dynamic, Eigen::RowMajor> J(3, k);
  for (PointSample& s : *samples) {
    if (!s.noise.stated()) continue;
    PathPointJacobians(path, values.data(), PathAngles(path.LocalAngles(s.q)), nullptr, J.data());
    if (!s.measurement_noise) s.measurement_noise = s.noise;
    s.noise = NoiseModel::FromCovariance(s.noise.Covariance() + sigma_rad * sigma_rad * J * J.transpose());
  }
}

std::string PointKind::GuessInitialValues(const SampleBuilder<PointKind>& builder,
                                          const MutableBlocks& blocks,
                                          const std::vector<bool>& free_model_blocks) const {
  const int tb = registration_block, rb = registration_block + 1;
  const int n = builder.num_samples();
  if (tb < 0 || !free_model_blocks[tb] || !free_model_blocks[rb] || n < 3) return {};
  ConstBlocks view;
  view.model.assign(blocks.model.begin(), blocks.model.end());
  view.own.assign(blocks.own.begin(), blocks.own.end());
  double* t = blocks.model[tb];
  double* r = blocks.model[rb];
  Eigen::Affine3d F = Eigen::Translation3d(t[0], t[1], t[2]) * Eigen::Quaterniond(r[3], r[0], r[1], r[2]);
  // Measured points (tracker frame) and where the current values put them in
  // the root frame.
  Eigen::Matrix3Xd measured(3, n), root(3, n);
  double before = 0;
  for (int i = 0; i < n; ++i) {
    const PointSample& s = builder.samples()[i];
    const Eigen::Vector3d predicted = builder.EndPoint(view, s.q);
    measured.col(i) = s.target;
    root.col(i) = F * predicted;
    before += (predicted - s.target).squaredNorm();
  }
  const Eigen::Matrix4d T = Eigen::umeyama(measured, root, false);
  const Eigen::Affine3d G(T);
  double after = 0;
  for (int i = 0; i < n; ++i) after += (G.inverse() * root.col(i) - measured.col(i)).squaredNorm();
  before = std::sqrt(before / n);
  after = std::sqrt(after / n);
  if (!(after < before)) return {};
  const Eigen::Quaterniond q(G.rotation());
  for (int k = 0; k < 3; ++k) t[k] = G.translation()[k];
  r[0] = q.x();
  r[1] = q.y();
  r[2] = q.z();
  r[3] = q.w();
  return "frame '" + reference_frame + "' registered to the nominal model (Umeyama, " + std::to_string(n) +
         " points): rms " + Length(before) + " -> " + Length(after);
}

}  // namespace calib
