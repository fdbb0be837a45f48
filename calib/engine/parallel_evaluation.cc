#include "calib/engine/parallel_evaluation.h"

#include <algorithm>
#include <cstring>
#include <thread>

namespace calib {

CachedCost::CachedCost(const ceres::CostFunction* inner, std::vector<double*> blocks)
    : inner_(inner), blocks_(std::move(blocks)) {
  set_num_residuals(inner->num_residuals());
  *mutable_parameter_block_sizes() = inner->parameter_block_sizes();
  size_t total = 0;
  for (int32_t size : inner->parameter_block_sizes()) total += size;
  at_.resize(total);
  residuals_.resize(inner->num_residuals());
  for (int32_t size : inner->parameter_block_sizes()) {
    jacobians_.emplace_back(static_cast<size_t>(size) * inner->num_residuals());
  }
  SetJacobiansWanted(std::vector<bool>(blocks_.size(), true));
}

void CachedCost::SetJacobiansWanted(std::vector<bool> wanted) {
  wanted_ = std::move(wanted);
  wanted_jacobians_.clear();
  for (size_t b = 0; b < blocks_.size(); ++b) wanted_jacobians_.push_back(wanted_[b] ? jacobians_[b].data() : nullptr);
}

void CachedCost::Refresh(bool jacobians) {
  const std::vector<int32_t>& sizes = parameter_block_sizes();
  double* at = at_.data();
  for (size_t b = 0; b < blocks_.size(); ++b) {
    std::memcpy(at, blocks_[b], sizes[b] * sizeof(double));
    at += sizes[b];
  }
  ok_ = inner_->Evaluate(blocks_.data(), residuals_.data(), jacobians ? wanted_jacobians_.data() : nullptr);
  has_jacobians_ = jacobians;
  valid_ = true;
}

bool CachedCost::CacheMatches(double const* const* parameters, double** jacobians) const {
  if (!valid_ || (jacobians != nullptr) != has_jacobians_) return false;
  const std::vector<int32_t>& sizes = parameter_block_sizes();
  for (size_t b = 0; jacobians && b < sizes.size(); ++b) {
    if ((jacobians[b] != nullptr) != wanted_[b]) return false;
  }
  const double* at = at_.data();
  for (size_t b = 0; b < sizes.size(); ++b) {
    if (std::memcmp(at, parameters[b], sizes[b] * sizeof(double)) != 0) return false;
    at += sizes[b];
  }
  return true;
}

bool CachedCost::Evaluate(double const* const* parameters, double* residuals, double** jacobians) const {
  if (!CacheMatches(parameters, jacobians)) return inner_->Evaluate(parameters, residuals, jacobians);
  if (!ok_) return false;
  std::copy(residuals_.begin(), residuals_.end(), residuals);
  for (size_t b = 0; jacobians && b < jacobians_.size(); ++b) {
    if (jacobians[b] != nullptr) std::copy(jacobians_[b].begin(), jacobians_[b].end(), jacobians[b]);
  }
  return true;
}

void ParallelEvaluation::MatchConstantBlocks(const ceres::Problem& problem) {
  for (CachedCost* cost : costs_) {
    std::vector<bool> wanted;
    for (double* block : cost->blocks()) wanted.push_back(!problem.IsParameterBlockConstant(block));
    cost->SetJacobiansWanted(wanted);
  }
  have_point_ = false;
}

void ParallelEvaluation::PrepareForEvaluation(bool evaluate_jacobians, bool new_evaluation_point) {
  if (!new_evaluation_point && have_point_ && have_jacobians_ == evaluate_jacobians) return;
  const size_t n = costs_.size();
  const size_t threads = std::max<size_t>(1, std::min<size_t>(threads_, n));
  auto range = [&](size_t t) {
    for (size_t i = n * t / threads; i < n * (t + 1) / threads; ++i) costs_[i]->Refresh(evaluate_jacobians);
  };
  std::vector<std::thread> pool;
  for (size_t t = 1; t < threads; ++t) pool.emplace_back(range, t);
  range(0);
  for (std::thread& th : pool) th.join();
  have_point_ = true;
  have_jacobians_ = evaluate_jacobians;
}

}  // namespace calib
