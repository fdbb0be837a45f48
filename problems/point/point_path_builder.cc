#include "problems/point/point_path_builder.h"

#include <algorithm>
#include <cmath>

#include "models/base/errors.h"
#include "problems/point/path_jacobian.h"
#include "problems/point/point_residual.h"

namespace calib {

void AddEncoderNoise(const KinematicPath& path,
                     const std::vector<const double*>& values,
                     double sigma_rad,
                     std::vector<PointSample>* samples) {
  const int k = static_cast<int>(path.Variables().size());
  Eigen::Matrix<double, 3, Eigen::Dynamic, Eigen::RowMajor> J(3, k);
  for (PointSample& s : *samples) {
    if (!s.noise.stated()) continue;
    PathPointJacobians(path, values.data(), PathAngles(path.LocalAngles(s.q)), nullptr, J.data());
    if (!s.point_noise) s.point_noise = s.noise;
    s.noise = NoiseModel::FromCovariance(s.noise.Covariance() + sigma_rad * sigma_rad * J * J.transpose());
  }
}

PointPathBuilder::PointPathBuilder(std::string kind,
                                   std::shared_ptr<const KinematicPath> path,
                                   std::vector<PointSample> samples,
                                   LossOptions loss,
                                   double correction_sigma_rad)
    : kind_(std::move(kind)),
      path_(std::move(path)),
      samples_(std::move(samples)),
      loss_(std::move(loss)),
      correction_sigma_rad_(correction_sigma_rad) {}

int PointPathBuilder::NuisanceSize() const {
  return correction_sigma_rad_ > 0 ? static_cast<int>(path_->Variables().size()) : 0;
}

void PointPathBuilder::AddResidualBlocks(const MutableBlocks& blocks,
                                         ceres::Problem* problem,
                                         std::vector<ceres::ResidualBlockId>* ids,
                                         const ResidualOptions& options) const {
  std::vector<double*> path_blocks;
  for (int b : path_->blocks()) path_blocks.push_back(blocks.model[b]);
  // One loss object shared by the dataset's blocks; the problem owns it.
  ceres::LossFunction* loss = MakeLoss(options.loss ? *options.loss : loss_);
  for (size_t i = 0; i < samples_.size(); ++i) {
    const PointSample& s = samples_[i];
    const Eigen::Matrix3d whitening = ResidualToMetres(static_cast<int>(i)).inverse();
    if (correction_sigma_rad_ > 0) {
      std::vector<double*> with_correction = path_blocks;
      with_correction.push_back(blocks.nuisance.at(i));
      ids->push_back(problem->AddResidualBlock(
          new CorrectedPointCost(path_, s.q, s.target, whitening, correction_sigma_rad_), loss, with_correction));
      continue;
    }
    ceres::CostFunction* cost = options.numeric_derivatives
                                    ? PointResidual::CreateNumeric(path_, s.q, s.target, whitening)
                                : options.chain_autodiff ? PointResidual::Create(path_, s.q, s.target, whitening)
                                                         : new PointCost(path_, s.q, s.target, whitening);
    ids->push_back(problem->AddResidualBlock(cost, loss, path_blocks));
  }
}

bool PointPathBuilder::noise_stated() const {
  return std::all_of(samples_.begin(), samples_.end(), [](const PointSample& s) { return s.noise.stated(); });
}

double PointPathBuilder::equivalent_sigma_m() const {
  if (samples_.empty()) return 1.0;
  std::vector<double> per_axis;
  for (const PointSample& s : samples_) per_axis.push_back(s.noise.EquivalentSigma());
  std::sort(per_axis.begin(), per_axis.end());
  return per_axis[per_axis.size() / 2];
}

Eigen::MatrixXd PointPathBuilder::ResidualToMetres(int sample) const {
  const PointSample& s = samples_[sample];
  return s.noise.SqrtCovariance(s.weight);
}

Eigen::Vector3d PointPathBuilder::Predict(const ConstBlocks& values, const std::vector<double>& q) const {
  std::vector<const double*> v;
  for (int b : path_->blocks()) v.push_back(values.model[b]);
  return path_->Evaluate<double>(v.data(), q.data()).topRightCorner<3, 1>();
}

std::vector<double> PointPathBuilder::SampleErrors(const ConstBlocks& values) const {
  std::vector<double> errors;
  for (const PointSample& s : samples_) errors.push_back((Predict(values, s.q) - s.target).norm());
  return errors;
}

std::vector<Eigen::Vector3d> PointPathBuilder::PredictPoints(const ConstBlocks& values,
                                                             const std::vector<std::vector<double>>& q) const {
  std::vector<Eigen::Vector3d> out;
  for (const std::vector<double>& c : q) out.push_back(Predict(values, c));
  return out;
}

std::unique_ptr<ProblemBuilder> PointPathBuilder::Subset(const std::vector<int>& indices) const {
  std::vector<PointSample> picked;
  for (int i : indices) picked.push_back(samples_.at(i));
  return std::make_unique<PointPathBuilder>(kind_, path_, std::move(picked), loss_, correction_sigma_rad_);
}

std::unique_ptr<ProblemBuilder> PointPathBuilder::Resampled(const ConstBlocks& truth,
                                                            double encoder_sigma_rad,
                                                            std::mt19937_64* rng) const {
  std::normal_distribution<double> unit(0.0, 1.0);
  std::vector<PointSample> noisy = samples_;
  for (size_t i = 0; i < noisy.size(); ++i) {
    const PointSample& p = samples_[i];
    const Eigen::MatrixXd s =
        p.point_noise ? p.point_noise->SqrtCovariance(p.weight) : ResidualToMetres(static_cast<int>(i));
    noisy[i].target = Predict(truth, samples_[i].q);
    if (rng == nullptr) continue;
    const Eigen::Vector3d white(unit(*rng), unit(*rng), unit(*rng));
    noisy[i].target += s * white;
    if (encoder_sigma_rad > 0) {
      for (double& q : noisy[i].q) q += encoder_sigma_rad * unit(*rng);
    }
  }
  return std::make_unique<PointPathBuilder>(kind_, path_, std::move(noisy), loss_, correction_sigma_rad_);
}

std::vector<std::vector<double>> PointPathBuilder::Configurations() const {
  std::vector<std::vector<double>> out;
  for (const auto& s : samples_) out.push_back(s.q);
  return out;
}

std::vector<PathJoint> PointPathBuilder::path() const {
  std::vector<PathJoint> out;
  for (const PathStep& s : path_->steps()) {
    if (s.kind == PathStep::kLink) out.push_back({s.block, s.reversed});  // DH block = joint index
  }
  return out;
}

}  // namespace calib
