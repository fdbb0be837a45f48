// The residual every path kind shares: a measurement predicted from the point
// at the end of a kinematic path (in the path's start frame) and from blocks
// of the kind's own, against the measured value,
//
//   r = [ W (h(p(Phi, theta + delta), own) - m) ;  delta / sigma_q ]
//
// h: the kind's measurement function (MeasurementKind::Predict, written once
// as a template over the scalar), m: the sample's measured value (kResiduals
// numbers), W: the square-root information of that measurement, p: the end
// point (problems/path_jacobian.h). The second row block is there only with
// errors in variables: delta, a block of the sample's own, corrects its
// recorded joint angles (the path's own, KinematicPath::Variables() order)
// under an encoder prior sigma_q; without it delta = 0 and there are no
// prior rows. Parameter blocks: KinematicPath::blocks(), then the own blocks
// the sample reads (MeasurementKind::OwnBlocksOf), then delta.
//
// Three ways to differentiate the same equation, from that one declaration:
// - PathMeasurementCost: the chain rule across the path (PathPointJacobians)
//   and jets only over h's few inputs (p and the own values) — the engine's;
// - PathMeasurementFunctor through ceres::DynamicAutoDiffCostFunction: jets
//   of every parameter through the whole chain (the reference the chain rule
//   is held to, and a baseline of calib bench);
// - the same functor through ceres::DynamicNumericDiffCostFunction (central
//   differences: what tools without autodiff get).
#pragma once

#include <ceres/dynamic_autodiff_cost_function.h>
#include <ceres/dynamic_numeric_diff_cost_function.h>
#include <ceres/jet.h>

#include <Eigen/Core>
#include <memory>
#include <stdexcept>
#include <type_traits>
#include <vector>

#include "models/kinematic_path.h"
#include "problems/path_jacobian.h"
#include "problems/problem_builder.h"

namespace calib {

namespace kind_traits {
template <class Kind, class = void>
struct HasEndPoint : std::false_type {};
template <class Kind>
struct HasEndPoint<Kind, std::void_t<decltype(Kind::kEndPoint)>> : std::true_type {};

// The point on the path's end frame that sample s measures: a kind's
// kEndPoint member (a board's corner) or, without one, null for the frame's
// origin.
template <class Kind>
const Eigen::Vector3d* EndPointOf(const typename Kind::Sample& s) {
  if constexpr (HasEndPoint<Kind>::value) {
    return &(s.*Kind::kEndPoint);
  } else {
    (void)s;
    return nullptr;
  }
}

// The kind's Predict; false when it says the measurement has no prediction
// there (a point behind a camera). A Predict returning void always has one.
template <class Kind, typename T>
bool CallPredict(const Kind& kind, const typename Kind::Sample& s, const T* p, T const* const* own, T* h) {
  if constexpr (std::is_same_v<decltype(kind.Predict(s, p, own, h)), bool>) {
    return kind.Predict(s, p, own, h);
  } else {
    kind.Predict(s, p, own, h);
    return true;
  }
}
}  // namespace kind_traits

// What one residual block needs besides the kind: the sample, its whitening
// W, the sizes of the own blocks it reads, and the encoder prior of its
// angle corrections (0: none).
template <class Kind>
struct PathResidualData {
  static constexpr int kResiduals = Kind::kResiduals;
  using Whitening = Eigen::Matrix<double, kResiduals, kResiduals>;
  using Value = Eigen::Matrix<double, kResiduals, 1>;

  std::shared_ptr<const Kind> kind;
  std::shared_ptr<const KinematicPath> path;
  typename Kind::Sample sample;
  std::vector<int> own_sizes;
  Value measured = Value::Zero();
  Whitening whitening = Whitening::Identity();
  double correction_sigma_rad = 0;

  int num_path_blocks() const { return static_cast<int>(path->block_sizes().size()); }
  int num_own_blocks() const { return static_cast<int>(own_sizes.size()); }
  int num_angles() const { return static_cast<int>(path->Variables().size()); }
  int num_residuals() const { return kResiduals + (correction_sigma_rad > 0 ? num_angles() : 0); }
  std::vector<int> BlockSizes() const {
    std::vector<int> sizes = path->block_sizes();
    sizes.insert(sizes.end(), own_sizes.begin(), own_sizes.end());
    if (correction_sigma_rad > 0) sizes.push_back(num_angles());
    return sizes;
  }
};

// The chain-rule cost: h and its derivatives with respect to p and the own
// values through jets of 3 + Kind::kOwnValues directions, then
//   dr/dpath_b = W dh/dp dp/dpath_b,  dr/down = W dh/down,
//   dr/ddelta = [W dh/dp dp/dtheta ; I / sigma_q].
template <class Kind>
class PathMeasurementCost : public ceres::CostFunction {
 public:
  static constexpr int kResiduals = Kind::kResiduals;
  static constexpr int kLocal = 3 + Kind::kOwnValues;
  using Jet = ceres::Jet<double, kLocal>;
  using RowMajor = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

  explicit PathMeasurementCost(PathResidualData<Kind> data)
      : d_(std::move(data)), q_(d_.path->LocalAngles(d_.sample.q)), angles_(q_) {
    int own_values = 0;
    for (int size : d_.own_sizes) own_values += size;
    if (own_values > Kind::kOwnValues) throw std::logic_error("a sample reads more own values than its kind declares");
    set_num_residuals(d_.num_residuals());
    *mutable_parameter_block_sizes() = d_.BlockSizes();
  }

  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override {
    const int np = d_.num_path_blocks(), no = d_.num_own_blocks(), k = d_.num_angles();
    const bool corrected = d_.correction_sigma_rad > 0;
    const double* delta = corrected ? parameters[np + no] : nullptr;
    const bool want_angles = corrected && jacobians != nullptr && jacobians[np + no] != nullptr;
    thread_local std::vector<double> scratch, angle_jacobian;
    thread_local std::vector<double*> pointers;
    const std::vector<int>& sizes = d_.path->block_sizes();
    pointers.assign(np, nullptr);
    if (jacobians != nullptr) {
      size_t total = 0;
      for (int b = 0; b < np; ++b) total += jacobians[b] ? 3 * sizes[b] : 0;
      scratch.resize(total);
      for (int b = 0, at = 0; b < np; ++b) {
        if (jacobians[b] == nullptr) continue;
        pointers[b] = scratch.data() + at;
        at += 3 * sizes[b];
      }
    }
    angle_jacobian.resize(3 * static_cast<size_t>(k));
    const Eigen::Vector3d* end_point = kind_traits::EndPointOf<Kind>(d_.sample);
    const Eigen::Vector3d p = [&] {
      if (!corrected) {
        return PathPointJacobians(
            *d_.path, parameters, angles_, jacobians ? pointers.data() : nullptr, nullptr, end_point);
      }
      thread_local PathAngles corrected_angles;  // per thread: costs are evaluated concurrently
      corrected_angles.Assign(q_, delta);
      return PathPointJacobians(*d_.path,
                                parameters,
                                corrected_angles,
                                jacobians ? pointers.data() : nullptr,
                                want_angles ? angle_jacobian.data() : nullptr,
                                end_point);
    }();
    // The value in double precision (as every other evaluation of the kind),
    // the derivatives of h from jets.
    Eigen::Matrix<double, kResiduals, 1> h;
    if (!kind_traits::CallPredict(*d_.kind, d_.sample, p.data(), parameters + np, h.data())) return false;
    Eigen::Map<Eigen::Matrix<double, kResiduals, 1>> r(residuals);
    r = d_.whitening * (h - d_.measured);
    for (int j = 0; corrected && j < k; ++j) residuals[kResiduals + j] = delta[j] / d_.correction_sigma_rad;
    if (jacobians == nullptr) return true;

    const Eigen::Matrix<double, kResiduals, kLocal> dh = LocalDerivatives(p, parameters + np);
    const Eigen::Matrix<double, kResiduals, 3> A = d_.whitening * dh.template leftCols<3>();
    const int rows = d_.num_residuals();
    for (int b = 0; b < np; ++b) {
      if (jacobians[b] == nullptr) continue;
      const Eigen::Map<const RowMajor> dp(pointers[b], 3, sizes[b]);
      Eigen::Map<RowMajor> out(jacobians[b], rows, sizes[b]);
      if (!corrected) {
        out = A * dp;
        continue;
      }
      // Through a temporary, whose product kernel rounds differently: the
      // order the corrected point cost always summed in (results bit for bit).
      const RowMajor J = A * dp;
      out.setZero();
      out.topRows(kResiduals) = J;
    }
    for (int o = 0, at = 3; o < no; at += d_.own_sizes[o], ++o) {
      if (jacobians[np + o] == nullptr) continue;
      Eigen::Map<RowMajor> out(jacobians[np + o], rows, d_.own_sizes[o]);
      if (corrected) out.setZero();
      out.topRows(kResiduals) = d_.whitening * dh.middleCols(at, d_.own_sizes[o]);
    }
    if (want_angles) {
      Eigen::Map<RowMajor> out(jacobians[np + no], rows, k);
      out.topRows(kResiduals) = A * Eigen::Map<const RowMajor>(angle_jacobian.data(), 3, k);
      out.bottomRows(k) = Eigen::MatrixXd::Identity(k, k) / d_.correction_sigma_rad;
    }
    return true;
  }

 private:
  // dh / d(p, own values), kResiduals x kLocal.
  Eigen::Matrix<double, kResiduals, kLocal> LocalDerivatives(const Eigen::Vector3d& p,
                                                             double const* const* own) const {
    // Fixed arrays: no allocation per evaluation (the constructor checked the sizes).
    constexpr int kMaxOwn = Kind::kOwnValues > 0 ? Kind::kOwnValues : 1;
    Jet pj[3], values[kMaxOwn];
    const Jet* own_jets[kMaxOwn];
    for (int i = 0; i < 3; ++i) pj[i] = Jet(p[i], i);
    if constexpr (Kind::kOwnValues > 0) {
      for (int o = 0, used = 0; o < d_.num_own_blocks(); ++o) {
        own_jets[o] = values + used;
        for (int c = 0; c < d_.own_sizes[o]; ++c, ++used) values[used] = Jet(own[o][c], 3 + used);
      }
    }
    Jet h[kResiduals];
    kind_traits::CallPredict(*d_.kind, d_.sample, pj, own_jets, h);  // it projects: the value did
    Eigen::Matrix<double, kResiduals, kLocal> dh;
    for (int i = 0; i < kResiduals; ++i) dh.row(i) = h[i].v.transpose();
    return dh;
  }

  PathResidualData<Kind> d_;
  std::vector<double> q_;  // recorded angles, the path's own
  PathAngles angles_;      // the same with their sines and cosines
};

// The same equation over every block at once, for DynamicAutoDiffCostFunction
// and DynamicNumericDiffCostFunction.
template <class Kind>
struct PathMeasurementFunctor {
  static constexpr int kResiduals = Kind::kResiduals;
  // Derivative passes of 16 parameters: at most 4 passes for a 14-joint path.
  static constexpr int kStride = 16;

  explicit PathMeasurementFunctor(PathResidualData<Kind> data)
      : d_(std::move(data)), q_(d_.path->LocalAngles(d_.sample.q)) {}

  template <typename T>
  bool operator()(T const* const* blocks, T* residuals) const {
    const int np = d_.num_path_blocks(), no = d_.num_own_blocks(), k = d_.num_angles();
    const bool corrected = d_.correction_sigma_rad > 0;
    std::vector<T> q(q_.size());
    for (size_t i = 0; i < q_.size(); ++i) q[i] = corrected ? T(q_[i]) + blocks[np + no][i] : T(q_[i]);
    const Matrix4<T> T_start_end = d_.path->template EvaluateLocal<T>(blocks, q.data());
    T p[3] = {T_start_end(0, 3), T_start_end(1, 3), T_start_end(2, 3)};
    if (const Eigen::Vector3d* c = kind_traits::EndPointOf<Kind>(d_.sample)) {
      for (int i = 0; i < 3; ++i) {
        p[i] += T_start_end(i, 0) * (*c)[0] + T_start_end(i, 1) * (*c)[1] + T_start_end(i, 2) * (*c)[2];
      }
    }
    T h[kResiduals];
    if (!kind_traits::CallPredict(*d_.kind, d_.sample, p, blocks + np, h)) return false;
    Eigen::Matrix<T, kResiduals, 1> e;
    for (int i = 0; i < kResiduals; ++i) e[i] = h[i] - T(d_.measured[i]);
    Eigen::Map<Eigen::Matrix<T, kResiduals, 1>> r(residuals);
    r = d_.whitening.template cast<T>() * e;
    for (int j = 0; corrected && j < k; ++j) residuals[kResiduals + j] = blocks[np + no][j] / d_.correction_sigma_rad;
    return true;
  }

 private:
  PathResidualData<Kind> d_;
  std::vector<double> q_;
};

template <class Kind>
ceres::CostFunction* MakePathCost(PathResidualData<Kind> data, Derivatives derivatives) {
  if (derivatives == Derivatives::kChainRule) return new PathMeasurementCost<Kind>(std::move(data));
  const std::vector<int> sizes = data.BlockSizes();
  const int residuals = data.num_residuals();
  auto configure = [&](auto* cost) {
    for (int size : sizes) cost->AddParameterBlock(size);
    cost->SetNumResiduals(residuals);
    return cost;
  };
  using Functor = PathMeasurementFunctor<Kind>;
  if (derivatives == Derivatives::kChainAutodiff) {
    return configure(
        new ceres::DynamicAutoDiffCostFunction<Functor, Functor::kStride>(new Functor(std::move(data))));
  }
  return configure(new ceres::DynamicNumericDiffCostFunction<Functor, ceres::CENTRAL>(new Functor(std::move(data))));
}

}  // namespace calib
