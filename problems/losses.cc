#include "problems/losses.h"

#include <cmath>

namespace calib {

bool LossOptions::IsValid(std::string* error) const {
  if (type != "none" && type != "huber" && type != "cauchy" && type != "soft_l1" && type != "sum_of_norms") {
    *error = "loss type must be one of none, huber, cauchy, soft_l1, sum_of_norms; got '" + type + "'";
    return false;
  }
  if (!(scale > 0) || !std::isfinite(scale)) {
    *error = "loss scale must be a positive number";
    return false;
  }
  return true;
}

ceres::LossFunction* MakeLoss(const LossOptions& options) {
  if (options.type == "huber") return new ceres::HuberLoss(options.scale);
  if (options.type == "cauchy") return new ceres::CauchyLoss(options.scale);
  if (options.type == "soft_l1") return new ceres::SoftLOneLoss(options.scale);
  if (options.type == "sum_of_norms") return new SumOfNormsLoss(options.scale);
  return nullptr;
}

void SumOfNormsLoss::Evaluate(double s, double rho[3]) const {
  const double root = std::sqrt(s + epsilon_ * epsilon_);
  rho[0] = 2.0 * (root - epsilon_);
  rho[1] = 1.0 / root;
  rho[2] = -0.5 / (root * root * root);
}

}  // namespace calib
