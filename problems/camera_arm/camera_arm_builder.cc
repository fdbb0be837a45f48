// Builder for "camera_arm" datasets (seed 002's cube placements): one point
// residual per placement,
//   r = W (T_camera_hand(Phi, q_neck, q_arm) * 0 - p_camera),
// the cube centre predicted in the camera frame through the reversed neck
// chain (camera -> head -> root) and the forward arm chain (root -> hand),
// against the stereo measurement; W = chol(Sigma_stereo(p_camera))^-1. The
// equivalent base-frame form is arm FK * cube-in-hand - neck FK * T_neck_camera *
// p_camera. With a camera frame fixed to the root (an external sensor) the
// path has no neck.
#include "problems/camera_arm/camera_arm_builder.h"

#include <algorithm>
#include <cmath>

namespace calib {

CameraArmBuilder::CameraArmBuilder(const DatasetSpec& spec, const RobotModel& model)
    : data_(LoadCameraArmDataset(spec.path, model)) {
    Attachment from, to;
    model.FrameAttachment(data_.camera_frame, &from);
    model.FrameAttachment(data_.hand_frame, &to);
    if (!data_.has_stereo && !(spec.sigma_m > 0) && !(data_.common.position_sigma_m > 0)) {
      throw InputError(spec.path.string() + ": give a stereo model (\"stereo\") or position_sigma_m for the noise");
    }
    Init(spec, model, from, to, data_.has_stereo ? 1.0 : data_.common.position_sigma_m, data_.common.truth_file);
    for (const CameraArmSample& s : data_.samples) {
      PointSample p{s.q, s.p_camera, s.weight};
      if (data_.has_stereo && !(spec.sigma_m > 0)) p.covariance = data_.stereo.Covariance(s.p_camera);
      samples_.push_back(p);
    }
    for (const CameraArmSample& s : data_.held_out) held_out_q_.push_back(s.q);
    std::vector<double> per_axis;
    for (const PointSample& p : samples_) {
      per_axis.push_back(p.covariance.isZero() ? PointPathBuilder::sigma_m() : std::sqrt(p.covariance.trace() / 3));
    }
    std::sort(per_axis.begin(), per_axis.end());
    equivalent_sigma_m_ = per_axis.empty() ? PointPathBuilder::sigma_m() : per_axis[per_axis.size() / 2];
}

namespace {


const bool kRegistered = RegisterBuilder("camera_arm", [](const DatasetSpec& spec, const RobotModel& model) {
  return std::unique_ptr<ProblemBuilder>(new CameraArmBuilder(spec, model));
});

}  // namespace
}  // namespace calib
