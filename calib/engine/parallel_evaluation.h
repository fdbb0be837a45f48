// Residual and Jacobian evaluation on several threads, reproducible from run
// to run. Ceres 2.1 evaluates residual blocks on num_threads threads that take
// blocks as they come and sum the cost and the gradient per thread: the sums'
// order, and so their last bits, change from run to run (two 2-thread runs of
// the seed-1 job differed in 334 lines of result.json). Here Ceres runs
// single-threaded over blocks whose cost functions answer from a cache; the
// cache is filled before each evaluation (ceres::EvaluationCallback) by
// `threads` threads over fixed contiguous ranges of blocks, each block written
// to its own storage, so Ceres sees the same numbers whatever the partition.
// Runs are byte-identical whatever the thread count, provided the problem's
// columns come in a fixed order (calib/engine/assembly.cc adds the blocks in
// the order the residuals use them, not by address).
#pragma once

#include <ceres/ceres.h>

#include <memory>
#include <vector>

namespace calib {

// A residual block's cost function answering from the values last computed by
// Refresh() when the request is the one the cache answers: the same parameter
// values (compared exactly) and the same Jacobians asked for (a cost function
// may compute its residual along another path when it also gives Jacobians, so
// a residual-only request is not answered from a Jacobian evaluation); else it
// computes directly (Problem::Evaluate, the covariance, a point the cache did
// not see). Answers are thus bit for bit those of the inner cost function.
class CachedCost : public ceres::CostFunction {
 public:
  // `inner` is not owned; `blocks` are the residual block's parameter blocks.
  CachedCost(const ceres::CostFunction* inner, std::vector<double*> blocks);

  // The blocks Ceres asks Jacobians for (those not held constant); all by default.
  void SetJacobiansWanted(std::vector<bool> wanted);
  const std::vector<double*>& blocks() const { return blocks_; }
  void Refresh(bool jacobians);
  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override;

  const ceres::CostFunction& inner() const { return *inner_; }

 private:
  bool CacheMatches(double const* const* parameters, double** jacobians) const;

  const ceres::CostFunction* inner_;
  std::vector<double*> blocks_;
  std::vector<bool> wanted_;
  bool valid_ = false;  // a Refresh() happened
  bool ok_ = false;     // the inner Evaluate() succeeded
  bool has_jacobians_ = false;
  std::vector<double> at_;  // the parameter values of the cache, blocks concatenated
  std::vector<double> residuals_;
  std::vector<std::vector<double>> jacobians_;  // per block, row-major rows x size
  std::vector<double*> wanted_jacobians_;       // into jacobians_ where wanted_, else null
};

class ParallelEvaluation : public ceres::EvaluationCallback {
 public:
  explicit ParallelEvaluation(int threads) : threads_(threads) {}

  // Takes ownership of nothing; the costs must outlive the evaluations.
  void Add(CachedCost* cost) { costs_.push_back(cost); }
  void PrepareForEvaluation(bool evaluate_jacobians, bool new_evaluation_point) override;
  // After the parameter set is applied: Jacobians only of blocks not held constant.
  void MatchConstantBlocks(const ceres::Problem& problem);

 private:
  int threads_;
  std::vector<CachedCost*> costs_;
  bool have_point_ = false;
  bool have_jacobians_ = false;
};

}  // namespace calib
