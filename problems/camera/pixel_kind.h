// "pixel" samples: a camera seeing a point, one reprojection residual per
// observed point,
//
//   r = W (pi(K, D, T_camera_end(Phi, theta) c) - m)      [2, whitened, unitless]
//
// The path runs from the camera's optical frame (z forward, x right, y down)
// to the frame the point is fixed on: a marker on the end effector seen by a
// camera fixed to the base (eye-to-hand), a board's corner seen by a camera
// on the flange (eye-in-hand), a cube seen by a head camera at the end of
// the neck. c: the point in that end frame [m] (a corner's position on its
// board, a marker's offset); pi: the camera's projection
// (models/camera_model.h) with focal block K = (fx, fy, cx, cy) [px] and
// distortion D; m: the observed pixel (u, v) [px]; W = sqrt(w) / sigma I for
// isotropic pixel noise sigma [px], or the inverse square root of a stated
// 2 x 2 covariance. A board whose pose is unknown is a frame of the model
// with a free pose, at the end of the path. The camera's intrinsics are two
// blocks of the kind's own, "<camera>.focal" (coordinates <camera>.fx, .fy,
// .cx, .cy [px]) and "<camera>.distortion" (<camera>.k1 ... [unitless]),
// fixed unless the job frees them. A point that does not project (behind the
// camera, or nearly in its plane) fails the evaluation: Ceres rejects a step
// that takes a point there, and UnprojectedSamples names the samples that
// start there.
#pragma once

#include <Eigen/Core>
#include <memory>
#include <string>
#include <vector>

#include "models/camera_model.h"
#include "models/kinematic_path.h"
#include "problems/sample_builder.h"

namespace calib {

struct PixelSample : SampleBase {
  PixelSample() { noise = NoiseModel::Unstated(2); }  // of the pixel [px]
  Eigen::Vector3d point = Eigen::Vector3d::Zero();    // the observed point in the path's end frame [m]
  Eigen::Vector2d pixel = Eigen::Vector2d::Zero();    // where it was seen (u, v) [px]
};

struct PixelKind : MeasurementKind {
  using Sample = PixelSample;
  static constexpr int kResiduals = 2;
  static constexpr int kOwnValues = 12;  // the focal block (4) and at most 8 distortion coefficients
  static constexpr auto kMeasured = &PixelSample::pixel;
  static constexpr auto kEndPoint = &PixelSample::point;

  std::string camera;  // prefix of the intrinsics' names
  CameraIntrinsics intrinsics;

  // False for a point that does not project.
  template <typename T>
  bool Predict(const Sample&, const T* p, T const* const* own, T* h) const {
    return ProjectPoint(intrinsics.projection, own[0], own[1], p, h);
  }
  std::vector<BlockInfo> OwnBlocks() const;
  ParameterValues OwnInitialValues() const;
  std::vector<int> OwnBlocksOf(const Sample&) const { return {0, 1}; }
};

using PixelBuilder = SampleBuilder<PixelKind>;
extern template class SampleBuilder<PixelKind>;

// Throws InputError naming the camera for intrinsics that CheckIntrinsics
// refuses, an empty camera name, a sample whose pixel or point is not finite
// or whose noise is not 2-dimensional.
std::unique_ptr<PixelBuilder> MakePixelBuilder(std::shared_ptr<const KinematicPath> path,
                                               std::string camera,
                                               CameraIntrinsics intrinsics,
                                               std::vector<PixelSample> samples,
                                               LossOptions loss,
                                               double correction_sigma_rad = 0);

// The samples whose point does not project at `values` (sample indices, in
// order): behind the camera at the start of a solve, or a wrong mount.
std::vector<int> UnprojectedSamples(const PixelBuilder& builder, const ConstBlocks& values);

}  // namespace calib
