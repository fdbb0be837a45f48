// "closed_loop" samples: a contact held while the joints move (seed 000,
// section IV). Samples come in contact groups; within a group the contact is
// one point fixed in the touched frame. An unknown contact is a parameter
// block of the builder's own, "<group>" with coordinates <group>.x, .y, .z [m]
// (free unless the job fixes it, and eliminable: a Schur solver treats the
// groups like the points of bundle adjustment); a known one (a trusted taxel,
// a calibrated fixture point) is data. Two hands held together (palm to palm)
// and a fingertip on a fixed point in the world (touched frame: root) are the
// same kind. One ContactCost per sample.
#pragma once

#include <Eigen/Core>
#include <memory>
#include <string>
#include <vector>

#include "models/kinematic_path.h"
#include "problems/losses.h"
#include "problems/noise_model.h"
#include "problems/problem_builder.h"

namespace calib {

struct ContactGroup {
  std::string name;                                 // the block's and its coordinates' prefix
  Eigen::Vector3d point = Eigen::Vector3d::Zero();  // initial (unknown) or known value, touched frame [m]
  bool known = false;
};

struct ContactSample {
  std::vector<double> q;  // every model variable [rad]
  int group = 0;          // index into the builder's groups
  // What p_e - c_g was measured to be: zero for a held contact; synthetic
  // measurements (Monte Carlo) put the truth's residual plus noise here.
  Eigen::Vector3d offset = Eigen::Vector3d::Zero();
  double weight = 1.0;
  NoiseModel noise = NoiseModel::Unstated(3);  // how well the contact is held [m]
};

class ClosedLoopBuilder : public ProblemBuilder {
 public:
  // Throws InputError for duplicate group names, a group without samples, or
  // a sample naming no group.
  // `every_group_sampled`: a group without samples is an error (a dataset);
  // false for subsets, whose groups stay while their samples go.
  ClosedLoopBuilder(std::shared_ptr<const KinematicPath> path,
                    std::vector<ContactGroup> groups,
                    std::vector<ContactSample> samples,
                    LossOptions loss,
                    bool every_group_sampled = true);

  const std::string& kind() const override { return kind_; }
  int num_samples() const override { return static_cast<int>(samples_.size()); }
  std::vector<BlockInfo> OwnBlocks() const override;  // one per unknown group, in group order
  ParameterValues OwnInitialValues() const override;
  void AddResidualBlocks(const MutableBlocks& blocks,
                         ceres::Problem* problem,
                         std::vector<ceres::ResidualBlockId>* ids,
                         const ResidualOptions& options) const override;
  bool noise_stated() const override;
  double equivalent_sigma_m() const override;
  Eigen::MatrixXd ResidualToMetres(int sample) const override;
  // ||p_e - c_g|| per sample [m].
  std::vector<double> SampleErrors(const ConstBlocks& values) const override;
  // The touching point in the touched frame.
  std::vector<Eigen::Vector3d> PredictPoints(const ConstBlocks& values,
                                             const std::vector<std::vector<double>>& q) const override;
  std::unique_ptr<ProblemBuilder> Subset(const std::vector<int>& indices) const override;
  // The same configurations with offsets p_e - c_g that `truth` predicts plus
  // noise from each sample's noise model (and encoder noise on the angles).
  std::unique_ptr<ProblemBuilder> Resampled(const ConstBlocks& truth,
                                            double encoder_sigma_rad,
                                            std::mt19937_64* rng) const override;
  std::vector<PathJoint> path() const override;
  const KinematicPath* MeasuredPath() const override { return path_.get(); }
  std::vector<std::vector<double>> Configurations() const override;

  const std::vector<ContactGroup>& groups() const { return groups_; }
  const std::vector<ContactSample>& samples() const { return samples_; }
  const KinematicPath& kinematic_path() const { return *path_; }
  // The own-block index of group g (-1: known).
  int OwnBlockOf(int g) const { return own_of_group_[g]; }
  // The contact of group g under `values` (its block, or the known point).
  Eigen::Vector3d Contact(const ConstBlocks& values, int g) const;
  Eigen::Vector3d Touching(const ConstBlocks& values, const std::vector<double>& q) const;

 private:
  std::string kind_ = "closed_loop";
  std::shared_ptr<const KinematicPath> path_;
  std::vector<ContactGroup> groups_;
  std::vector<ContactSample> samples_;
  std::vector<int> own_of_group_;
  LossOptions loss_;
};

}  // namespace calib
