#include "problems/position/position_builder.h"

#include <Eigen/Geometry>
#include <cmath>
#include <cstdio>

namespace calib {

PositionBuilder::PositionBuilder(std::shared_ptr<const KinematicPath> path,
                                 std::vector<PointSample> samples,
                                 LossOptions loss,
                                 std::string reference_frame,
                                 int registration_block)
    : PointPathBuilder("position", std::move(path), std::move(samples), std::move(loss)),
      reference_frame_(std::move(reference_frame)),
      registration_block_(registration_block) {}

std::unique_ptr<ProblemBuilder> PositionBuilder::Wrap(std::unique_ptr<ProblemBuilder> plain) const {
  const auto& p = static_cast<const PointPathBuilder&>(*plain);
  return std::make_unique<PositionBuilder>(path_, p.samples(), loss_, reference_frame_, registration_block_);
}

std::unique_ptr<ProblemBuilder> PositionBuilder::Subset(const std::vector<int>& indices) const {
  return Wrap(PointPathBuilder::Subset(indices));
}

std::unique_ptr<ProblemBuilder> PositionBuilder::Resampled(const ConstBlocks& truth,
                                                           double encoder_sigma_rad,
                                                           std::mt19937_64* rng) const {
  return Wrap(PointPathBuilder::Resampled(truth, encoder_sigma_rad, rng));
}

std::string PositionBuilder::GuessInitialValues(const MutableBlocks& blocks,
                                                const std::vector<bool>& free_model_blocks) const {
  const int tb = registration_block_, rb = registration_block_ + 1;
  const int n = num_samples();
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
    const Eigen::Vector3d predicted = Predict(view, samples_[i].q);
    measured.col(i) = samples_[i].target;
    root.col(i) = F * predicted;
    before += (predicted - samples_[i].target).squaredNorm();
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
  char line[200];
  std::snprintf(line,
                sizeof line,
                "frame '%s' registered to the nominal model (Umeyama, %d points): rms %.4g m -> %.4g m",
                reference_frame_.c_str(),
                n,
                before,
                after);
  return line;
}

std::unique_ptr<PointPathBuilder> MakePositionBuilder(const RobotModel& model,
                                                      const std::string& frame,
                                                      const std::string& reference_frame,
                                                      std::vector<PointSample> samples,
                                                      LossOptions loss) {
  const int f = model.FrameIndex(reference_frame);
  const int registration = f >= 0 && model.frames[f].parent_joint < 0 ? model.TranslationBlock(f) : -1;
  return std::make_unique<PositionBuilder>(
      FramePath(model, reference_frame, frame), std::move(samples), std::move(loss), reference_frame, registration);
}

}  // namespace calib
