// "planar" samples: the end effector or a probe touching a plane whose pose is
// unknown (a table, a fixture's faces). One point-on-plane residual per touch;
// each plane is estimated as two blocks of the builder's own, its unit normal
// ("<plane>.normal", tangent coordinates <plane>.n1, <plane>.n2 [rad]) and
// offset ("<plane>.offset", coordinate <plane>.d [m]), in the path's start
// frame. A plane sees only the probe's motion along its normal: motion within
// it and rotation about its normal are left to other planes (or to nothing).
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

struct Plane {
  std::string name;                                   // prefix of the plane's parameter names
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();  // initial unit normal, start frame of the path
  double offset_m = 0;                                // initial offset: the plane is n . x = d
};

struct PlaneSample {
  std::vector<double> q;  // every model variable [rad]
  int plane = 0;          // index into the builder's planes
  double distance_m = 0;  // measured signed distance of the probe from the plane (0: a touch)
  double weight = 1.0;
  NoiseModel noise = NoiseModel::Unstated(1);  // of that distance, along the normal [m]
};

class PlanarBuilder : public ProblemBuilder {
 public:
  // Throws InputError for a plane without a unit normal, duplicate plane
  // names, or a sample naming no plane.
  PlanarBuilder(std::shared_ptr<const KinematicPath> path,
                std::vector<Plane> planes,
                std::vector<PlaneSample> samples,
                LossOptions loss);

  const std::string& kind() const override { return kind_; }
  int num_samples() const override { return static_cast<int>(samples_.size()); }
  std::vector<BlockInfo> OwnBlocks() const override;
  ParameterValues OwnInitialValues() const override;
  void AddResidualBlocks(const MutableBlocks& blocks,
                         ceres::Problem* problem,
                         std::vector<ceres::ResidualBlockId>* ids,
                         const ResidualOptions& options) const override;
  bool noise_stated() const override;
  double equivalent_sigma_m() const override;
  Eigen::MatrixXd ResidualToMetres(int sample) const override;
  // |n . p - d - s| per sample [m].
  std::vector<double> SampleErrors(const ConstBlocks& values) const override;
  // The probe point in the path's start frame.
  std::vector<Eigen::Vector3d> PredictPoints(const ConstBlocks& values,
                                             const std::vector<std::vector<double>>& q) const override;
  std::unique_ptr<ProblemBuilder> Subset(const std::vector<int>& indices) const override;
  std::unique_ptr<ProblemBuilder> Resampled(const ConstBlocks& truth,
                                            double encoder_sigma_rad,
                                            std::mt19937_64* rng) const override;
  std::vector<PathJoint> path() const override;
  const KinematicPath* MeasuredPath() const override { return path_.get(); }
  std::vector<std::vector<double>> Configurations() const override;

  const std::vector<Plane>& planes() const { return planes_; }
  const std::vector<PlaneSample>& samples() const { return samples_; }
  // n . p - d of sample i's configuration under `values`.
  double SignedDistance(const ConstBlocks& values, const PlaneSample& s) const;

 private:
  Eigen::Vector3d Probe(const ConstBlocks& values, const std::vector<double>& q) const;
  std::string kind_ = "planar";
  std::shared_ptr<const KinematicPath> path_;
  std::vector<Plane> planes_;
  std::vector<PlaneSample> samples_;
  LossOptions loss_;
};

}  // namespace calib
