#include "problems/closed_loop/closed_loop_builder.h"

#include <algorithm>
#include <set>

#include "models/base/errors.h"
#include "problems/closed_loop/contact_residual.h"
#include "problems/point/point_residual.h"

namespace calib {

ClosedLoopBuilder::ClosedLoopBuilder(std::shared_ptr<const KinematicPath> path,
                                     std::vector<ContactGroup> groups,
                                     std::vector<ContactSample> samples,
                                     LossOptions loss,
                                     bool every_group_sampled)
    : path_(std::move(path)), groups_(std::move(groups)), samples_(std::move(samples)), loss_(std::move(loss)) {
  std::set<std::string> names;
  for (const ContactGroup& g : groups_) {
    if (!names.insert(g.name).second) throw InputError("contact group '" + g.name + "' is named twice");
  }
  std::vector<int> count(groups_.size(), 0);
  for (const ContactSample& s : samples_) {
    if (s.group < 0 || s.group >= static_cast<int>(groups_.size())) {
      throw InputError("a closed-loop sample names contact group " + std::to_string(s.group) +
                       ", which does not exist");
    }
    ++count[s.group];
  }
  int own = 0;
  for (size_t g = 0; g < groups_.size(); ++g) {
    if (count[g] == 0 && every_group_sampled)
      throw InputError("contact group '" + groups_[g].name + "' has no samples");
    own_of_group_.push_back(groups_[g].known ? -1 : own++);
  }
}

std::vector<BlockInfo> ClosedLoopBuilder::OwnBlocks() const {
  std::vector<BlockInfo> blocks;
  for (const ContactGroup& g : groups_) {
    if (g.known) continue;
    BlockInfo b;
    b.name = g.name;
    b.size = 3;
    b.coordinates = {g.name + ".x", g.name + ".y", g.name + ".z"};
    b.units = {Unit::kMetre, Unit::kMetre, Unit::kMetre};
    b.free_by_default = true;
    blocks.push_back(std::move(b));
  }
  return blocks;
}

ParameterValues ClosedLoopBuilder::OwnInitialValues() const {
  ParameterValues v;
  for (const ContactGroup& g : groups_) {
    if (!g.known) v.push_back({g.point.x(), g.point.y(), g.point.z()});
  }
  return v;
}

void ClosedLoopBuilder::AddResidualBlocks(const MutableBlocks& blocks,
                                          ceres::Problem* problem,
                                          std::vector<ceres::ResidualBlockId>* ids,
                                          const ResidualOptions& options) const {
  std::vector<double*> path_blocks;
  for (int b : path_->blocks()) path_blocks.push_back(blocks.model[b]);
  ceres::LossFunction* loss = MakeLoss(options.loss ? *options.loss : loss_);  // shared; the problem owns it
  for (size_t i = 0; i < samples_.size(); ++i) {
    const ContactSample& s = samples_[i];
    const Eigen::Matrix3d whitening = ResidualToMetres(static_cast<int>(i)).inverse();
    const int own = own_of_group_[s.group];
    if (own < 0) {  // a known contact: a point residual with a fixed target
      const Eigen::Vector3d target = groups_[s.group].point + s.offset;
      ceres::CostFunction* cost = options.numeric_derivatives
                                      ? PointResidual::CreateNumeric(path_, s.q, target, whitening)
                                  : options.chain_autodiff ? PointResidual::Create(path_, s.q, target, whitening)
                                                           : new PointCost(path_, s.q, target, whitening);
      ids->push_back(problem->AddResidualBlock(cost, loss, path_blocks));
      continue;
    }
    std::vector<double*> all = path_blocks;
    all.push_back(blocks.own[own]);
    ceres::CostFunction* cost = options.numeric_derivatives
                                    ? ContactResidual::CreateNumeric(path_, s.q, s.offset, whitening)
                                : options.chain_autodiff ? ContactResidual::Create(path_, s.q, s.offset, whitening)
                                                         : new ContactCost(path_, s.q, s.offset, whitening);
    ids->push_back(problem->AddResidualBlock(cost, loss, all));
  }
}

bool ClosedLoopBuilder::noise_stated() const {
  return std::all_of(samples_.begin(), samples_.end(), [](const ContactSample& s) { return s.noise.stated(); });
}

double ClosedLoopBuilder::equivalent_sigma_m() const {
  if (samples_.empty()) return 1.0;
  std::vector<double> sigma;
  for (const ContactSample& s : samples_) sigma.push_back(s.noise.EquivalentSigma());
  std::sort(sigma.begin(), sigma.end());
  return sigma[sigma.size() / 2];
}

Eigen::MatrixXd ClosedLoopBuilder::ResidualToMetres(int sample) const {
  const ContactSample& s = samples_[sample];
  return s.noise.SqrtCovariance(s.weight);
}

Eigen::Vector3d ClosedLoopBuilder::Touching(const ConstBlocks& values, const std::vector<double>& q) const {
  std::vector<const double*> v;
  for (int b : path_->blocks()) v.push_back(values.model[b]);
  return path_->Evaluate<double>(v.data(), q.data()).topRightCorner<3, 1>();
}

Eigen::Vector3d ClosedLoopBuilder::Contact(const ConstBlocks& values, int g) const {
  const int own = own_of_group_[g];
  if (own < 0) return groups_[g].point;
  return Eigen::Map<const Eigen::Vector3d>(values.own[own]);
}

std::vector<double> ClosedLoopBuilder::SampleErrors(const ConstBlocks& values) const {
  std::vector<double> errors;
  for (const ContactSample& s : samples_) {
    errors.push_back((Touching(values, s.q) - Contact(values, s.group) - s.offset).norm());
  }
  return errors;
}

std::vector<Eigen::Vector3d> ClosedLoopBuilder::PredictPoints(const ConstBlocks& values,
                                                              const std::vector<std::vector<double>>& q) const {
  std::vector<Eigen::Vector3d> out;
  for (const std::vector<double>& c : q) out.push_back(Touching(values, c));
  return out;
}

std::unique_ptr<ProblemBuilder> ClosedLoopBuilder::Subset(const std::vector<int>& indices) const {
  // Every group stays (the problem's layout holds their contact blocks); a
  // group left without samples is read by no residual and stays out of the solve.
  std::vector<ContactSample> picked;
  for (int i : indices) picked.push_back(samples_.at(i));
  return std::make_unique<ClosedLoopBuilder>(path_, groups_, std::move(picked), loss_, false);
}

std::unique_ptr<ProblemBuilder> ClosedLoopBuilder::Resampled(const ConstBlocks& truth,
                                                             double encoder_sigma_rad,
                                                             std::mt19937_64* rng) const {
  std::normal_distribution<double> unit(0.0, 1.0);
  std::vector<ContactSample> noisy = samples_;
  for (size_t i = 0; i < noisy.size(); ++i) {
    const Eigen::MatrixXd S = ResidualToMetres(static_cast<int>(i));
    noisy[i].offset = Touching(truth, samples_[i].q) - Contact(truth, samples_[i].group);
    if (rng == nullptr) continue;
    const Eigen::Vector3d white(unit(*rng), unit(*rng), unit(*rng));
    noisy[i].offset += S * white;
    if (encoder_sigma_rad > 0) {
      for (double& q : noisy[i].q) q += encoder_sigma_rad * unit(*rng);
    }
  }
  return std::make_unique<ClosedLoopBuilder>(path_, groups_, std::move(noisy), loss_);
}

std::vector<std::vector<double>> ClosedLoopBuilder::Configurations() const {
  std::vector<std::vector<double>> out;
  for (const auto& s : samples_) out.push_back(s.q);
  return out;
}

std::vector<PathJoint> ClosedLoopBuilder::path() const {
  std::vector<PathJoint> out;
  for (const PathStep& s : path_->steps()) {
    if (s.kind == PathStep::kLink) out.push_back({s.block, s.reversed});
  }
  return out;
}

}  // namespace calib
