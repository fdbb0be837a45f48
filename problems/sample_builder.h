// One builder for every kind whose samples measure something of the point at
// the end of a kinematic path (a skin touch, a tracker's reflector, a cube in
// the camera, a probe on a plane, a held contact): SampleBuilder<Kind> gives
// subsets, resampling, per-sample noise, blocks of the kind's own, per-sample
// angle corrections and the costs (problems/path_cost.h); a kind declares only
// what is its own:
//
//   struct PlanarKind : MeasurementKind {
//     using Sample = PlaneSample;                 // a SampleBase with the kind's fields
//     static constexpr int kResiduals = 1;        // numbers in one measurement
//     static constexpr int kOwnValues = 4;        // own-block values one sample reads, at most
//     static constexpr auto kMeasured = &PlaneSample::distance_m;  // double or Vector3d member
//     template <typename T>                       // the measurement from the end point p
//     void Predict(const Sample&, const T* p, T const* const* own, T* h) const;
//     // and, when it has blocks of its own (a plane, a contact point):
//     std::vector<BlockInfo> OwnBlocks() const;
//     ParameterValues OwnInitialValues() const;
//     std::vector<int> OwnBlocksOf(const Sample&) const;  // OwnBlocks() indices, Predict's order
//   };
//
// Predict is the kind's one equation; the chain rule, autodiff of the whole
// chain and numeric differences are all derived from it. A kind whose data
// give initial values (a tracker's registration) adds GuessInitialValues.
#pragma once

#include <Eigen/Core>
#include <algorithm>
#include <limits>
#include <memory>
#include <optional>
#include <random>
#include <string>
#include <type_traits>
#include <vector>

#include "models/kinematic_path.h"
#include "problems/losses.h"
#include "problems/noise_model.h"
#include "problems/path_cost.h"
#include "problems/problem_builder.h"

namespace calib {

// What every sample holds; a kind's sample type adds its measured value.
struct SampleBase {
  std::vector<double> q;  // every model variable [rad]
  double weight = 1.0;
  NoiseModel noise;  // of the measured value: what whitens its residual
  // The measurement's own noise when `noise` also holds the encoders' share
  // (AddEncoderNoise): what Monte Carlo draws before perturbing the angles.
  std::optional<NoiseModel> measurement_noise;
};

// The defaults of a kind: no blocks of its own, nothing to guess.
struct MeasurementKind {
  static constexpr int kOwnValues = 0;
  std::vector<BlockInfo> OwnBlocks() const { return {}; }
  ParameterValues OwnInitialValues() const { return {}; }
  template <class Sample>
  std::vector<int> OwnBlocksOf(const Sample&) const {
    return {};
  }
  template <class Builder>
  std::string GuessInitialValues(const Builder&, const MutableBlocks&, const std::vector<bool>&) const {
    return {};
  }
};

namespace sample_value {
// A sample's measured value as a vector, whether stored as a number or a point.
inline Eigen::Matrix<double, 1, 1> Get(double x) { return Eigen::Matrix<double, 1, 1>(x); }
inline Eigen::Vector2d Get(const Eigen::Vector2d& x) { return x; }
inline Eigen::Vector3d Get(const Eigen::Vector3d& x) { return x; }
inline void Set(double* x, const Eigen::Matrix<double, 1, 1>& v) { *x = v[0]; }
inline void Set(Eigen::Vector2d* x, const Eigen::Vector2d& v) { *x = v; }
inline void Set(Eigen::Vector3d* x, const Eigen::Vector3d& v) { *x = v; }
}  // namespace sample_value

// The residual block of one sample (what SampleBuilder adds for it; tests
// and benchmarks make single costs with it): W whitens the measurement,
// `correction_sigma_rad` > 0 adds the sample's angle corrections;
// `own_block_sizes`: the sizes of kind->OwnBlocks(), when known.
template <class Kind>
PathResidualData<Kind> SampleResidualData(std::shared_ptr<const Kind> kind,
                                          std::shared_ptr<const KinematicPath> path,
                                          const typename Kind::Sample& sample,
                                          const Eigen::MatrixXd& whitening,
                                          double correction_sigma_rad = 0,
                                          std::vector<int> own_block_sizes = {}) {
  PathResidualData<Kind> d;
  if (own_block_sizes.empty()) {
    for (const BlockInfo& b : kind->OwnBlocks()) own_block_sizes.push_back(b.size);
  }
  for (int o : kind->OwnBlocksOf(sample)) d.own_sizes.push_back(own_block_sizes.at(o));
  d.kind = std::move(kind);
  d.path = std::move(path);
  d.sample = sample;
  d.measured = sample_value::Get(sample.*Kind::kMeasured);
  d.whitening = whitening;
  d.correction_sigma_rad = correction_sigma_rad;
  return d;
}

template <class Kind>
class SampleBuilder : public ProblemBuilder {
 public:
  using Sample = typename Kind::Sample;
  static constexpr int kResiduals = Kind::kResiduals;
  using Value = Eigen::Matrix<double, kResiduals, 1>;
  static_assert(std::is_base_of_v<SampleBase, Sample>, "a kind's sample is a SampleBase");

  // `correction_sigma_rad` > 0: errors in variables, every sample's recorded
  // angles corrected by a block of its own under this encoder prior; 0: the
  // angles are taken as recorded.
  SampleBuilder(std::string kind_name,
                Kind kind,
                std::shared_ptr<const KinematicPath> path,
                std::vector<Sample> samples,
                LossOptions loss,
                double correction_sigma_rad = 0)
      : name_(std::move(kind_name)),
        kind_(std::make_shared<const Kind>(std::move(kind))),
        path_(std::move(path)),
        samples_(std::move(samples)),
        loss_(std::move(loss)),
        correction_sigma_rad_(correction_sigma_rad) {
    for (const BlockInfo& b : kind_->OwnBlocks()) own_sizes_.push_back(b.size);
  }

  const std::string& kind() const override { return name_; }
  int num_samples() const override { return static_cast<int>(samples_.size()); }
  std::vector<BlockInfo> OwnBlocks() const override { return kind_->OwnBlocks(); }
  ParameterValues OwnInitialValues() const override { return kind_->OwnInitialValues(); }
  int NuisanceSize() const override {
    return correction_sigma_rad_ > 0 ? static_cast<int>(path_->Variables().size()) : 0;
  }

  void AddResidualBlocks(const MutableBlocks& blocks,
                         ceres::Problem* problem,
                         std::vector<ceres::ResidualBlockId>* ids,
                         const ResidualOptions& options) const override {
    std::vector<double*> path_blocks;
    for (int b : path_->blocks()) path_blocks.push_back(blocks.model[b]);
    // One loss object shared by the dataset's blocks; the problem owns it.
    ceres::LossFunction* loss = MakeLoss(options.loss ? *options.loss : loss_);
    for (size_t i = 0; i < samples_.size(); ++i) {
      std::vector<double*> all = path_blocks;
      for (int o : kind_->OwnBlocksOf(samples_[i])) all.push_back(blocks.own[o]);
      if (correction_sigma_rad_ > 0) all.push_back(blocks.nuisance.at(i));
      ids->push_back(problem->AddResidualBlock(MakePathCost(ResidualData(i), options.derivatives), loss, all));
    }
  }

  // The residual block of sample i, as AddResidualBlocks makes it.
  PathResidualData<Kind> ResidualData(size_t i) const {
    return SampleResidualData(
        kind_, path_, samples_[i], ResidualToMetres(static_cast<int>(i)).inverse(), correction_sigma_rad_, own_sizes_);
  }

  bool noise_stated() const override {
    return std::all_of(samples_.begin(), samples_.end(), [](const Sample& s) { return s.noise.stated(); });
  }
  // The median over the samples of each one's equivalent sigma.
  double equivalent_sigma_m() const override {
    if (samples_.empty()) return 1.0;
    std::vector<double> sigma;
    for (const Sample& s : samples_) sigma.push_back(s.noise.EquivalentSigma());
    std::sort(sigma.begin(), sigma.end());
    return sigma[sigma.size() / 2];
  }
  Eigen::MatrixXd ResidualToMetres(int sample) const override {
    const Sample& s = samples_[sample];
    return s.noise.SqrtCovariance(s.weight);
  }

  // |h - m| per sample [m].
  std::vector<double> SampleErrors(const ConstBlocks& values) const override {
    std::vector<double> errors;
    for (const Sample& s : samples_) errors.push_back((Predicted(values, s) - Measured(s)).norm());
    return errors;
  }
  // The end point of the path at each configuration.
  std::vector<Eigen::Vector3d> PredictPoints(const ConstBlocks& values,
                                             const std::vector<std::vector<double>>& q) const override {
    std::vector<Eigen::Vector3d> out;
    for (const std::vector<double>& c : q) out.push_back(EndPoint(values, c));
    return out;
  }

  std::unique_ptr<ProblemBuilder> Subset(const std::vector<int>& indices) const override {
    std::vector<Sample> picked;
    for (int i : indices) picked.push_back(samples_.at(i));
    return With(std::move(picked));
  }
  std::unique_ptr<ProblemBuilder> Resampled(const ConstBlocks& truth,
                                            double encoder_sigma_rad,
                                            std::mt19937_64* rng) const override {
    std::normal_distribution<double> unit(0.0, 1.0);
    std::vector<Sample> noisy = samples_;
    for (size_t i = 0; i < noisy.size(); ++i) {
      const Sample& s = samples_[i];
      const Eigen::MatrixXd S = (s.measurement_noise ? *s.measurement_noise : s.noise).SqrtCovariance(s.weight);
      Value m = Predicted(truth, s);
      if (rng != nullptr) {
        m += S * Draw(unit, *rng);
        if (encoder_sigma_rad > 0) {
          for (double& q : noisy[i].q) q += encoder_sigma_rad * unit(*rng);
        }
      }
      sample_value::Set(&(noisy[i].*Kind::kMeasured), m);
    }
    return With(std::move(noisy));
  }

  std::string GuessInitialValues(const MutableBlocks& blocks,
                                 const std::vector<bool>& free_model_blocks) const override {
    return kind_->GuessInitialValues(*this, blocks, free_model_blocks);
  }

  std::vector<PathJoint> path() const override {
    std::vector<PathJoint> out;
    for (const PathStep& s : path_->steps()) {
      if (s.kind == PathStep::kLink) out.push_back({s.block, s.reversed});  // DH block = joint index
    }
    return out;
  }
  const KinematicPath* MeasuredPath() const override { return path_.get(); }
  std::vector<std::vector<double>> Configurations() const override {
    std::vector<std::vector<double>> out;
    for (const Sample& s : samples_) out.push_back(s.q);
    return out;
  }

  // End-of-path position in its start frame [m]; q: all model variables;
  // end_point: the point in the end frame (null: its origin).
  Eigen::Vector3d EndPoint(const ConstBlocks& values,
                           const std::vector<double>& q,
                           const Eigen::Vector3d* end_point = nullptr) const {
    std::vector<const double*> v;
    for (int b : path_->blocks()) v.push_back(values.model[b]);
    const Eigen::Matrix4d T = path_->Evaluate<double>(v.data(), q.data());
    if (end_point == nullptr) return T.template topRightCorner<3, 1>();
    return T.template topLeftCorner<3, 3>() * *end_point + T.template topRightCorner<3, 1>();
  }
  // What `values` predict sample s measures, h (NaN where the kind has no
  // prediction: a point behind a camera).
  Value Predicted(const ConstBlocks& values, const Sample& s) const {
    const Eigen::Vector3d p = EndPoint(values, s.q, kind_traits::EndPointOf<Kind>(s));
    std::vector<const double*> own;
    for (int o : kind_->OwnBlocksOf(s)) own.push_back(values.own[o]);
    Value h;
    if (!kind_traits::CallPredict(*kind_, s, p.data(), own.data(), h.data())) {
      h.setConstant(std::numeric_limits<double>::quiet_NaN());
    }
    return h;
  }
  static Value Measured(const Sample& s) { return sample_value::Get(s.*Kind::kMeasured); }

  const Kind& measurement() const { return *kind_; }
  const std::vector<Sample>& samples() const { return samples_; }
  const KinematicPath& kinematic_path() const { return *path_; }
  std::shared_ptr<const KinematicPath> shared_path() const { return path_; }
  const LossOptions& loss() const { return loss_; }
  double correction_sigma_rad() const { return correction_sigma_rad_; }

 private:
  std::unique_ptr<ProblemBuilder> With(std::vector<Sample> samples) const {
    auto b = std::make_unique<SampleBuilder>(*this);
    b->samples_ = std::move(samples);
    return b;
  }
  // Unit normal draws, one per measured number, the last first: the order
  // the point kinds' draws always had (GCC evaluated their three constructor
  // arguments right to left), kept so that simulated figures stay as published,
  // now stated rather than left to the compiler.
  static Value Draw(std::normal_distribution<double>& unit, std::mt19937_64& rng) {
    Value v;
    for (int i = kResiduals - 1; i >= 0; --i) v[i] = unit(rng);
    return v;
  }

  std::string name_;
  std::shared_ptr<const Kind> kind_;
  std::shared_ptr<const KinematicPath> path_;
  std::vector<Sample> samples_;
  LossOptions loss_;
  double correction_sigma_rad_ = 0;
  std::vector<int> own_sizes_;  // of OwnBlocks()
};

}  // namespace calib
