// Kinds whose samples say "a point at the end of a kinematic path, measured
// in the path's start frame" (skin_touch, position, camera_arm):
//
//   r = W (p_e(Phi, theta) - p_s)          [3, whitened, unitless]
//
// W: the square-root information of the measurement, sqrt(w) / sigma I for
// isotropic noise, chol(Sigma)^-1 for a stereo point whose depth is noisier.
// p_e: origin of the path's end frame expressed in its start frame; for a
// self-touch (Roncone et al. 2014, eq. 3) the floating-base chain taxel ->
// reversed touched arm -> touching arm -> fingertip, p_s the mean position of
// the activated taxels in the touched link's frame [m]. The 3-vector
// difference, not its norm, keeps the derivative defined at exact contact.
#pragma once

#include <Eigen/Core>
#include <memory>
#include <string>
#include <vector>

#include "models/kinematic_path.h"
#include "problems/sample_builder.h"

namespace calib {

struct PointSample : SampleBase {
  PointSample() = default;
  PointSample(std::vector<double> q_, const Eigen::Vector3d& target_, double weight_, NoiseModel noise_)
      : SampleBase{std::move(q_), weight_, std::move(noise_), std::nullopt}, target(target_) {}
  Eigen::Vector3d target = Eigen::Vector3d::Zero();  // measured point in the path's start frame [m]
};

struct PointKind : MeasurementKind {
  using Sample = PointSample;
  static constexpr int kResiduals = 3;
  static constexpr auto kMeasured = &PointSample::target;

  template <typename T>
  void Predict(const Sample&, const T* p, T const* const*, T* h) const {
    for (int i = 0; i < 3; ++i) h[i] = p[i];
  }

  // A tracker's registration: when the path starts at a frame attached to the
  // root (`registration_block`: its translation block, the rotation follows;
  // -1: none) and that frame is wholly free, its initial pose is the rigid
  // transform (Umeyama, no scale) that best maps the measured points onto the
  // positions the current values predict in the root frame.
  std::string reference_frame;
  int registration_block = -1;
  std::string GuessInitialValues(const SampleBuilder<PointKind>& builder,
                                 const MutableBlocks& blocks,
                                 const std::vector<bool>& free_model_blocks) const;
};

using PointPathBuilder = SampleBuilder<PointKind>;
extern template class SampleBuilder<PointKind>;

// Encoder noise of `sigma_rad` on every recorded angle added to each
// sample's noise, to first order: Sigma + sigma^2 J_q J_q^T with J_q, the
// point's derivative with respect to the path's angles, at the block values
// `values` (path.blocks() order). Samples whose noise is unstated stay so.
void AddEncoderNoise(const KinematicPath& path,
                     const std::vector<const double*>& values,
                     double sigma_rad,
                     std::vector<PointSample>* samples);

}  // namespace calib
