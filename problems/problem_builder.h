// The problem-builder interface: one builder per measurement kind turns typed
// in-memory samples into Ceres residual blocks. A builder owns its samples and
// their noise; it reads the model's parameter blocks and may add blocks of its
// own (a plane, a contact point), which the engine stores next to the model's.
// Loading, writing and simulated truths are the dataset side's (datasets/).
#pragma once

#include <ceres/problem.h>

#include <Eigen/Core>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "models/base/name_table.h"
#include "models/kinematic_path.h"
#include "problems/losses.h"
#include "problems/parameter_layout.h"

namespace calib {

// Where the values a builder reads are stored: a pointer per model block
// (RobotModel block order) and per block of its own (OwnBlocks() order).
template <typename P>
struct BlockView {
  std::vector<P> model;
  std::vector<P> own;
  // Per sample, its block of NuisanceSize() values (set by the assembly when
  // the builder has them; empty otherwise).
  std::vector<P> nuisance;
};
using MutableBlocks = BlockView<double*>;
using ConstBlocks = BlockView<const double*>;

// A path through the model that a builder reads, for reports (e.g. the seed's
// Table I lists the reversed links with negated parameters).
struct PathJoint {
  int joint = -1;
  bool reversed = false;
};

// How residuals are differentiated: the kind's own derivatives (the chain
// rule across the path, default), the whole chain through autodiff jets of
// every parameter (the reference the fast derivatives are checked and
// benchmarked against), or central numeric differences of the same equation
// (what tools without autodiff get, a baseline of calib bench).
enum class Derivatives { kChainRule, kChainAutodiff, kNumeric };
// chain_rule | chain_autodiff | numeric
const NameTable<Derivatives>& DerivativesNames();

struct ResidualOptions {
  Derivatives derivatives = Derivatives::kChainRule;
  // A loss for every block instead of the dataset's own (a bench setting).
  const LossOptions* loss = nullptr;
};

class ProblemBuilder {
 public:
  virtual ~ProblemBuilder() = default;
  virtual const std::string& kind() const = 0;
  virtual int num_samples() const = 0;

  // Parameter blocks of the builder's own, and their initial values.
  virtual std::vector<BlockInfo> OwnBlocks() const { return {}; }
  virtual ParameterValues OwnInitialValues() const { return {}; }

  // Per-sample unknowns that no report lists (errors in a sample's recorded
  // joint angles): when > 0, every sample's residual block reads a block of
  // this many values of its own, starting at zero, with its prior inside the
  // block. They touch one sample each, like the points of bundle adjustment:
  // Schur solvers eliminate them, and the analysis projects them out of each
  // sample's rows.
  virtual int NuisanceSize() const { return 0; }

  // Adds one residual block per sample, in sample order, to `problem`; the
  // pointed-to values must outlive it. Appends the ids to `ids`.
  virtual void AddResidualBlocks(const MutableBlocks& blocks,
                                 ceres::Problem* problem,
                                 std::vector<ceres::ResidualBlockId>* ids,
                                 const ResidualOptions& options) const = 0;

  // Whether every sample's noise was stated (else residuals are in metres and
  // covariances get scaled by the fitted variance); an equivalent per-axis
  // sigma for reports [m].
  virtual bool noise_stated() const = 0;
  virtual double equivalent_sigma_m() const = 0;
  // Matrix that turns sample i's whitened residual back into metres (the
  // square root of its covariance, divided by sqrt(weight)).
  virtual Eigen::MatrixXd ResidualToMetres(int sample) const = 0;

  // The size of each sample's error [m] under `values` (a point's distance,
  // a plane's |signed distance|).
  virtual std::vector<double> SampleErrors(const ConstBlocks& values) const = 0;
  // The measured point of the kind at each configuration `q` (all model
  // variables), for held-out comparisons of two sets of values; kinds that
  // measure no point return nothing.
  virtual std::vector<Eigen::Vector3d> PredictPoints(const ConstBlocks& values,
                                                     const std::vector<std::vector<double>>& q) const {
    (void)values;
    (void)q;
    return {};
  }

  // The same kind with the samples at `indices` (in that order) and the same
  // own blocks, so that a problem's layout stays valid for it.
  virtual std::unique_ptr<ProblemBuilder> Subset(const std::vector<int>& indices) const = 0;
  // The same poses with synthetic measurements: what `truth` predicts plus
  // noise drawn from each sample's noise model, then (when > 0) Gaussian noise
  // of `encoder_sigma_rad` on every recorded joint angle. For Monte Carlo.
  // A null `rng`: exactly what `truth` predicts at the recorded angles, no
  // noise at all (where the estimator lands without noise: the reference of
  // the truth check).
  virtual std::unique_ptr<ProblemBuilder> Resampled(const ConstBlocks& truth,
                                                    double encoder_sigma_rad,
                                                    std::mt19937_64* rng) const = 0;

  // Initial values the data themselves give, written into `blocks` before
  // solving where the model block is wholly free (`free_model_blocks`, RobotModel
  // block order): a tracker's registration fitted to the nominal model's
  // predictions. Returns a line for the log, empty when nothing was set.
  virtual std::string GuessInitialValues(const MutableBlocks& blocks,
                                         const std::vector<bool>& free_model_blocks) const {
    (void)blocks;
    (void)free_model_blocks;
    return {};
  }

  // Joints whose DH values the residuals read, in path order.
  virtual std::vector<PathJoint> path() const { return {}; }

  // The path the samples measure along, for kinds with one (null otherwise).
  // The frames at its ends belong to the measurement set-up rather than to
  // the robot (a tracker and its reflector, a camera and the object in the
  // hand, a probe tip): where a robot value and a set-up value form a
  // combination the data cannot see, the set-up value takes it.
  virtual const KinematicPath* MeasuredPath() const { return nullptr; }
  // Each sample's configuration (every model variable), in sample order.
  virtual std::vector<std::vector<double>> Configurations() const = 0;
};

}  // namespace calib
