// "position" samples: the measured position of a frame of the robot (a tool
// point, a reflector) in a reference frame (the root, a tracker or sensor
// frame), as a laser tracker or a probe gives them. One point residual each.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "problems/point/point_path_builder.h"

namespace calib {

// Position samples whose reference frame may be a tracker attached to the
// root: its pose (the registration) then gets an initial guess from the data,
// the rigid transform (Umeyama, no scale) that best maps the measured points
// onto the positions the current values predict in the root frame.
class PositionBuilder : public PointPathBuilder {
 public:
  // `registration_block`: the reference frame's translation block (its
  // rotation follows), or -1 when the frame is not attached to the root.
  PositionBuilder(std::shared_ptr<const KinematicPath> path,
                  std::vector<PointSample> samples,
                  LossOptions loss,
                  std::string reference_frame,
                  int registration_block);

  std::unique_ptr<ProblemBuilder> Subset(const std::vector<int>& indices) const override;
  std::unique_ptr<ProblemBuilder> Resampled(const ConstBlocks& truth,
                                            double encoder_sigma_rad,
                                            std::mt19937_64* rng) const override;
  std::string GuessInitialValues(const MutableBlocks& blocks,
                                 const std::vector<bool>& free_model_blocks) const override;

 private:
  std::unique_ptr<ProblemBuilder> Wrap(std::unique_ptr<ProblemBuilder> plain) const;
  std::string reference_frame_;
  int registration_block_ = -1;
};

// Throws InputError when the model lacks either frame ("root" is the root).
std::unique_ptr<PointPathBuilder> MakePositionBuilder(const RobotModel& model,
                                                      const std::string& frame,
                                                      const std::string& reference_frame,
                                                      std::vector<PointSample> samples,
                                                      LossOptions loss = {});

}  // namespace calib
