// Robust losses for residual blocks, including the seed's sum of Euclidean
// norms (seed 000, eq. 3) as a smoothed Ceres loss.
#pragma once

#include <ceres/loss_function.h>

#include <memory>
#include <string>

#include "models/base/name_table.h"

namespace calib {

enum class LossType { kNone, kHuber, kCauchy, kSoftL1, kSumOfNorms };
// none | huber | cauchy | soft_l1 | sum_of_norms
const NameTable<LossType>& LossTypeNames();

struct LossOptions {
  LossType type = LossType::kNone;
  // Scale of the loss in whitened units (sigma). For sum_of_norms: the
  // smoothing epsilon that keeps the derivative finite at a zero residual.
  double scale = 1.0;
  bool IsValid(std::string* error) const;
};

// nullptr for "none" (plain least squares). The caller owns the result.
ceres::LossFunction* MakeLoss(const LossOptions& options);

// rho(s) = 2 (sqrt(s + eps^2) - eps): Ceres minimises 1/2 sum rho(|r|^2), so the
// cost is sum sqrt(|r|^2 + eps^2) - eps, the sum of Euclidean norms of the
// residual blocks for |r| >> eps, with a finite gradient at r = 0.
class SumOfNormsLoss : public ceres::LossFunction {
 public:
  explicit SumOfNormsLoss(double epsilon) : epsilon_(epsilon) {}
  void Evaluate(double s, double rho[3]) const override;

 private:
  double epsilon_;
};

}  // namespace calib
