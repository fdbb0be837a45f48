#include "problems/losses.h"

#include <cmath>

namespace calib {

const NameTable<LossType>& LossTypeNames() {
  static const NameTable<LossType> names = {{LossType::kNone, "none"},
                                            {LossType::kHuber, "huber"},
                                            {LossType::kCauchy, "cauchy"},
                                            {LossType::kSoftL1, "soft_l1"},
                                            {LossType::kSumOfNorms, "sum_of_norms"}};
  return names;
}

bool LossOptions::IsValid(std::string* error) const {
  if (!(scale > 0) || !std::isfinite(scale)) {
    *error = "loss scale must be a positive number";
    return false;
  }
  return true;
}

ceres::LossFunction* MakeLoss(const LossOptions& options) {
  switch (options.type) {
    case LossType::kNone:
      return nullptr;
    case LossType::kHuber:
      return new ceres::HuberLoss(options.scale);
    case LossType::kCauchy:
      return new ceres::CauchyLoss(options.scale);
    case LossType::kSoftL1:
      return new ceres::SoftLOneLoss(options.scale);
    case LossType::kSumOfNorms:
      return new SumOfNormsLoss(options.scale);
  }
  return nullptr;
}

void SumOfNormsLoss::Evaluate(double s, double rho[3]) const {
  const double root = std::sqrt(s + epsilon_ * epsilon_);
  rho[0] = 2.0 * (root - epsilon_);
  rho[1] = 1.0 / root;
  rho[2] = -0.5 / (root * root * root);
}

}  // namespace calib
