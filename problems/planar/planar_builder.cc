#include "problems/planar/planar_builder.h"

#include <ceres/sphere_manifold.h>

#include <algorithm>
#include <cmath>
#include <set>

#include "models/base/errors.h"
#include "problems/planar/plane_residual.h"

namespace calib {

PlanarBuilder::PlanarBuilder(std::shared_ptr<const KinematicPath> path,
                             std::vector<Plane> planes,
                             std::vector<PlaneSample> samples,
                             LossOptions loss)
    : path_(std::move(path)), planes_(std::move(planes)), samples_(std::move(samples)), loss_(std::move(loss)) {
  std::set<std::string> names;
  for (const Plane& p : planes_) {
    if (!names.insert(p.name).second) throw InputError("planar: two planes are named '" + p.name + "'");
    if (!(std::abs(p.normal.norm() - 1.0) < 1e-9)) {
      throw InputError("planar: plane '" + p.name + "': the normal must be a unit vector");
    }
  }
  for (const PlaneSample& s : samples_) {
    if (s.plane < 0 || s.plane >= static_cast<int>(planes_.size())) {
      throw InputError("planar: a sample names plane " + std::to_string(s.plane) + " of " +
                       std::to_string(planes_.size()));
    }
  }
}

std::vector<BlockInfo> PlanarBuilder::OwnBlocks() const {
  std::vector<BlockInfo> blocks;
  for (const Plane& p : planes_) {
    BlockInfo normal;
    normal.name = p.name + ".normal";
    normal.size = 3;
    normal.coordinates = {p.name + ".n1", p.name + ".n2"};
    normal.units = {Unit::kRadian, Unit::kRadian};
    normal.euclidean = false;
    const std::string name = p.name;
    normal.manifold = [name](const std::vector<int>& fixed) -> ceres::Manifold* {
      if (!fixed.empty()) {
        throw InputError("plane '" + name + "': the normal's two directions are free together or fixed together");
      }
      return new ceres::SphereManifold<3>();
    };
    BlockInfo offset;
    offset.name = p.name + ".offset";
    offset.size = 1;
    offset.coordinates = {p.name + ".d"};
    offset.units = {Unit::kMetre};
    blocks.push_back(std::move(normal));
    blocks.push_back(std::move(offset));
  }
  return blocks;
}

ParameterValues PlanarBuilder::OwnInitialValues() const {
  ParameterValues v;
  for (const Plane& p : planes_) {
    v.push_back({p.normal.x(), p.normal.y(), p.normal.z()});
    v.push_back({p.offset_m});
  }
  return v;
}

void PlanarBuilder::AddResidualBlocks(const MutableBlocks& blocks,
                                      ceres::Problem* problem,
                                      std::vector<ceres::ResidualBlockId>* ids,
                                      const ResidualOptions& options) const {
  std::vector<double*> path_blocks;
  for (int b : path_->blocks()) path_blocks.push_back(blocks.model[b]);
  ceres::LossFunction* loss = MakeLoss(options.loss ? *options.loss : loss_);  // shared by the dataset's blocks; the problem owns it
  for (size_t i = 0; i < samples_.size(); ++i) {
    const PlaneSample& s = samples_[i];
    std::vector<double*> all = path_blocks;
    all.push_back(blocks.own[2 * s.plane]);
    all.push_back(blocks.own[2 * s.plane + 1]);
    const double whitening = s.noise.SqrtInformation(s.weight)(0, 0);
    ceres::CostFunction* cost = options.numeric_derivatives
                                    ? PlaneResidual::CreateNumeric(path_, s.q, s.distance_m, whitening)
                                : options.chain_autodiff ? PlaneResidual::Create(path_, s.q, s.distance_m, whitening)
                                                         : new PlaneCost(path_, s.q, s.distance_m, whitening);
    ids->push_back(problem->AddResidualBlock(cost, loss, all));
  }
}

bool PlanarBuilder::noise_stated() const {
  return std::all_of(samples_.begin(), samples_.end(), [](const PlaneSample& s) { return s.noise.stated(); });
}

double PlanarBuilder::equivalent_sigma_m() const {
  if (samples_.empty()) return 1.0;
  std::vector<double> sigma;
  for (const PlaneSample& s : samples_) sigma.push_back(s.noise.EquivalentSigma());
  std::sort(sigma.begin(), sigma.end());
  return sigma[sigma.size() / 2];
}

Eigen::MatrixXd PlanarBuilder::ResidualToMetres(int sample) const {
  const PlaneSample& s = samples_[sample];
  return s.noise.SqrtCovariance(s.weight);
}

Eigen::Vector3d PlanarBuilder::Probe(const ConstBlocks& values, const std::vector<double>& q) const {
  std::vector<const double*> v;
  for (int b : path_->blocks()) v.push_back(values.model[b]);
  return path_->Evaluate<double>(v.data(), q.data()).topRightCorner<3, 1>();
}

double PlanarBuilder::SignedDistance(const ConstBlocks& values, const PlaneSample& s) const {
  const Eigen::Map<const Eigen::Vector3d> n(values.own[2 * s.plane]);
  return n.dot(Probe(values, s.q)) - values.own[2 * s.plane + 1][0];
}

std::vector<double> PlanarBuilder::SampleErrors(const ConstBlocks& values) const {
  std::vector<double> errors;
  for (const PlaneSample& s : samples_) errors.push_back(std::abs(SignedDistance(values, s) - s.distance_m));
  return errors;
}

std::vector<Eigen::Vector3d> PlanarBuilder::PredictPoints(const ConstBlocks& values,
                                                          const std::vector<std::vector<double>>& q) const {
  std::vector<Eigen::Vector3d> out;
  for (const std::vector<double>& c : q) out.push_back(Probe(values, c));
  return out;
}

std::unique_ptr<ProblemBuilder> PlanarBuilder::Subset(const std::vector<int>& indices) const {
  std::vector<PlaneSample> picked;
  for (int i : indices) picked.push_back(samples_.at(i));
  return std::make_unique<PlanarBuilder>(path_, planes_, std::move(picked), loss_);
}

std::unique_ptr<ProblemBuilder> PlanarBuilder::Resampled(const ConstBlocks& truth,
                                                         double encoder_sigma_rad,
                                                         std::mt19937_64* rng) const {
  std::normal_distribution<double> unit(0.0, 1.0);
  std::vector<PlaneSample> noisy = samples_;
  for (size_t i = 0; i < noisy.size(); ++i) {
    noisy[i].distance_m = SignedDistance(truth, samples_[i]);
    if (rng == nullptr) continue;
    noisy[i].distance_m += ResidualToMetres(static_cast<int>(i))(0, 0) * unit(*rng);
    if (encoder_sigma_rad > 0) {
      for (double& q : noisy[i].q) q += encoder_sigma_rad * unit(*rng);
    }
  }
  return std::make_unique<PlanarBuilder>(path_, planes_, std::move(noisy), loss_);
}

std::vector<std::vector<double>> PlanarBuilder::Configurations() const {
  std::vector<std::vector<double>> out;
  for (const auto& s : samples_) out.push_back(s.q);
  return out;
}

std::vector<PathJoint> PlanarBuilder::path() const {
  std::vector<PathJoint> out;
  for (const PathStep& s : path_->steps()) {
    if (s.kind == PathStep::kLink) out.push_back({s.block, s.reversed});
  }
  return out;
}

}  // namespace calib
